//! How smooth a run's inputs were, as campaign metrics: the same five figures for every
//! study, each taken on the run's roughest input (the one with the most sign changes,
//! the most time at a limit, the largest jump), so that a campaign's quantiles show a
//! chattering command whichever input it is. `flop run` and `compare` print every
//! input's figures ([`crate::Output::trajectory`]).

use flop_runtime::{InputSmoothness, Trajectory};

use crate::campaign::{Metric, Worse};

/// The smoothness metrics every campaign appends to its own (in this order; their
/// values from [`values`]): sign changes and reversals per second, the share of time at
/// a limit, the count of jumps over a quarter of the range from one control period to
/// the next, and the largest jump as a share of the range.
pub const METRICS: [Metric; 5] = [
    Metric {
        key: "sign_changes_hz",
        label: "sign changes (the input with the most)",
        unit: "/s",
        decimals: 2,
        worse: Worse::Higher,
    },
    Metric {
        key: "reversals_hz",
        label: "reversals (the input with the most)",
        unit: "/s",
        decimals: 2,
        worse: Worse::Higher,
    },
    Metric {
        key: "at_limit_pct",
        label: "time at a limit (the input most at one)",
        unit: "%",
        decimals: 1,
        worse: Worse::Higher,
    },
    Metric {
        key: "quarter_jumps",
        label: "jumps over a quarter of the range (the input with the most)",
        unit: "",
        decimals: 0,
        worse: Worse::Higher,
    },
    Metric {
        key: "largest_jump_pct",
        label: "largest jump in a period, of its range",
        unit: "%",
        decimals: 1,
        worse: Worse::Higher,
    },
];

/// The values of [`METRICS`] for a run: the largest over its inputs of each figure;
/// the jump's share `None` when no input has a finite range, and all `None` for a run
/// of fewer than two samples.
pub fn values<const N: usize, const M: usize>(traj: &Trajectory<N, M>) -> [Option<f64>; 5] {
    if traj.t.len() < 2 {
        return [None; 5];
    }
    of(&traj.input_smoothness())
}

/// A run's own values, `own`, followed by its [`values`]: what
/// [`crate::Outcome::values`] holds for metrics made with [`crate::with_smoothness!`].
pub fn appended<const N: usize, const M: usize>(
    mut own: Vec<Option<f64>>,
    traj: &Trajectory<N, M>,
) -> Vec<Option<f64>> {
    own.extend(values(traj));
    own
}

/// The values of [`METRICS`] for the inputs' figures `inputs`.
pub fn of(inputs: &[InputSmoothness]) -> [Option<f64>; 5] {
    let largest =
        |f: fn(&InputSmoothness) -> Option<f64>| inputs.iter().filter_map(f).reduce(f64::max);
    [
        largest(|s| Some(s.sign_changes_per_s)),
        largest(|s| Some(s.reversals_per_s)),
        largest(|s| Some(100.0 * s.share_at_limit)),
        largest(|s| s.range.map(|_| s.quarter_range_jumps as f64)),
        largest(|s| s.largest_jump_share().map(|j| 100.0 * j)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_figure_is_the_roughest_inputs() {
        let a = flop_runtime::sim::smoothness::input_smoothness(
            &[0.0, 1.0, 2.0],
            &[1.0, -1.0, 1.0],
            &[true, true, true],
            Some(2.0),
        );
        let b = flop_runtime::sim::smoothness::input_smoothness(
            &[0.0, 1.0, 2.0],
            &[0.0, 0.5, 0.0],
            &[false, false, false],
            None,
        );
        assert_eq!(
            of(&[a, b]),
            [Some(1.0), Some(0.5), Some(100.0), Some(2.0), Some(100.0)]
        );
        assert_eq!(of(&[b]), [Some(0.0), Some(0.5), Some(0.0), None, None]);
        assert_eq!(values(&Trajectory::<1, 1>::default()), [None; 5]);
    }
}
