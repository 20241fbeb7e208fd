//! What a run records: each sample as a recorder receives it, and the trajectory that
//! keeps them all (with its CSV).

use std::io::Write;

use nalgebra::SVector;

use super::smoothness::{self, InputSmoothness};
use crate::controller::{Estimate, InputBox};

/// The most penalty terms the simulator records per sample (the first ones in the
/// controller's [`crate::Controller::penalty_terms`] order).
pub const MAX_RECORDED_TERMS: usize = 16;

/// One sample of a run, as a [`Recorder`] receives it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<'a, const N: usize, const M: usize> {
    /// Time, in seconds.
    pub t: f64,
    /// The state.
    pub x: SVector<f64, N>,
    /// The input applied to the plant (after saturation and actuator lag).
    pub u: SVector<f64, M>,
    /// The controller's command held from this time on, after saturation.
    pub command: SVector<f64, M>,
    /// The running cost J(t) so far.
    pub cost: f64,
    /// The controller's phase ([`crate::Controller::phase`]).
    pub phase: usize,
    /// The penalty terms as the controller sees them at `x`
    /// ([`crate::Controller::penalty_term_values`], named by [`crate::Controller::penalty_terms`]; at
    /// most [`MAX_RECORDED_TERMS`]).
    pub penalty_terms: &'a [f64],
    /// The input the controller's law asked for, before the controller's own limits
    /// ([`crate::Controller::last_clip`]; the controller's output where its limits did
    /// not act), held like `command`.
    pub asked: SVector<f64, M>,
    /// The controller's estimate of the state, held from the last control period
    /// ([`crate::Controller::estimate`]; `None` for a controller given the state).
    pub estimate: Option<Estimate<N>>,
    /// The wall-clock time of the controller's step taken at this sample, in seconds
    /// (`None` where the controller was not called): the clock read around
    /// [`crate::Controller::control`], its own cost (tens of nanoseconds) included.
    pub step_time: Option<f64>,
    /// The box `command` is held within (lower, upper): the controller's own limits
    /// ([`crate::Controller::input_limits`]) within the simulator's, or the simulator's
    /// alone; ±∞ where an input has no limit.
    pub limits: InputBox<M>,
}

/// Where a run's samples go: one call per integrator step (and one at the end).
pub trait Recorder<const N: usize, const M: usize> {
    /// Takes one sample.
    fn record(&mut self, sample: &Sample<'_, N, M>);

    /// Whether the run may end now, before its horizon (a goal reached: a lap
    /// finished, a target hit): asked after each sample, and the simulator stops at
    /// once when it says so. The default never does.
    fn finished(&self) -> bool {
        false
    }
}

impl<const N: usize, const M: usize, F: FnMut(&Sample<'_, N, M>)> Recorder<N, M> for F {
    fn record(&mut self, sample: &Sample<'_, N, M>) {
        self(sample)
    }
}

/// A recorded run: one sample per integrator step.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory<const N: usize, const M: usize> {
    /// Times, in seconds.
    pub t: Vec<f64>,
    /// States.
    pub x: Vec<SVector<f64, N>>,
    /// Inputs applied to the plant at each time (after saturation and actuator lag).
    pub u: Vec<SVector<f64, M>>,
    /// The controller's commands held from each time on, after saturation.
    pub command: Vec<SVector<f64, M>>,
    /// Running cost J(t) = ∫ ½eᵀQe + ½(u−u_T)ᵀR(u−u_T) + g(x) dt, e = x − x_T (angle
    /// states' errors modulo a turn).
    pub cost: Vec<f64>,
    /// The controller's phase at each time ([`crate::Controller::phase`]; 0 without phases).
    pub phase: Vec<usize>,
    /// Which states are angles (the plant's [`crate::Plant::ANGLE_STATES`]): compared with a
    /// target modulo a turn by [`Trajectory::settling_time`].
    pub angle_states: [bool; N],
    /// The names of the penalty terms recorded (the controller's
    /// [`crate::Controller::penalty_terms`], at most [`MAX_RECORDED_TERMS`]).
    pub penalty_term_names: &'static [&'static str],
    /// The penalty terms at each time, sample-major: those of sample k are
    /// `penalty_terms[k * names.len()..(k + 1) * names.len()]`
    /// ([`Trajectory::penalty_term`] gives one term's series).
    pub penalty_terms: Vec<f64>,
    /// The input the law asked for at each time, before the controller's limits
    /// (equal to `command` wherever no limit acted): where it differs from `command`,
    /// a limit cut it.
    pub asked: Vec<SVector<f64, M>>,
    /// The controller's estimate at each time (its mean and standard deviations), for
    /// a controller that has one ([`crate::Controller::estimate`]); empty otherwise.
    pub estimate: Vec<Estimate<N>>,
    /// The wall-clock time of each of the controller's steps, in seconds, in order
    /// ([`Sample::step_time`]; [`Trajectory::step_time_summary`] gives its quantiles).
    /// Not written to the CSV: it differs from run to run.
    pub step_times: Vec<f64>,
    /// Whether each input's command sat at a limit of [`Sample::limits`], per sample
    /// (for [`Trajectory::input_smoothness`]).
    pub at_limit: Vec<[bool; M]>,
    /// The widest box the commands were held within over the run (the union of the
    /// samples' [`Sample::limits`]); `None` before the first sample.
    pub limits: Option<InputBox<M>>,
}

/// The quantiles of a run's controller step times ([`Trajectory::step_time_summary`]),
/// in seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepTimes {
    /// How many steps were timed.
    pub steps: usize,
    /// The median.
    pub median: f64,
    /// The 99th percentile (nearest rank).
    pub p99: f64,
    /// The longest.
    pub max: f64,
}

impl core::fmt::Display for StepTimes {
    /// `median 0.21 µs, 99th percentile 0.48 µs, max 3.1 µs over 2,000 steps`.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let us = |s: f64| {
            let v = s * 1e6;
            if v < 10.0 {
                format!("{v:.2} µs")
            } else if v < 1000.0 {
                format!("{v:.1} µs")
            } else {
                format!("{:.2} ms", v / 1e3)
            }
        };
        write!(
            f,
            "median {}, 99th percentile {}, max {} over {} steps",
            us(self.median),
            us(self.p99),
            us(self.max),
            self.steps
        )
    }
}

impl<const N: usize, const M: usize> Default for Trajectory<N, M> {
    fn default() -> Self {
        Self {
            t: Vec::new(),
            x: Vec::new(),
            u: Vec::new(),
            command: Vec::new(),
            cost: Vec::new(),
            phase: Vec::new(),
            angle_states: [false; N],
            penalty_term_names: &[],
            penalty_terms: Vec::new(),
            asked: Vec::new(),
            estimate: Vec::new(),
            step_times: Vec::new(),
            at_limit: Vec::new(),
            limits: None,
        }
    }
}

impl<const N: usize, const M: usize> Recorder<N, M> for Trajectory<N, M> {
    fn record(&mut self, sample: &Sample<N, M>) {
        self.t.push(sample.t);
        self.x.push(sample.x);
        self.u.push(sample.u);
        self.command.push(sample.command);
        self.cost.push(sample.cost);
        self.phase.push(sample.phase);
        self.penalty_terms.extend_from_slice(sample.penalty_terms);
        self.asked.push(sample.asked);
        if let Some(estimate) = sample.estimate {
            self.estimate.push(estimate);
        }
        if let Some(time) = sample.step_time {
            self.step_times.push(time);
        }
        self.at_limit.push(core::array::from_fn(|j| {
            smoothness::at_limit(sample.command[j], &sample.limits, j)
        }));
        let (lo, hi) = sample.limits;
        self.limits = Some(match self.limits {
            None => (lo, hi),
            Some((l, h)) => (l.inf(&lo), h.sup(&hi)),
        });
    }
}

impl<const N: usize, const M: usize> Trajectory<N, M> {
    /// An empty trajectory with room for `samples` samples, for a plant with
    /// `angle_states`, recording the penalty terms `penalty_term_names`.
    pub fn with_capacity(
        samples: usize,
        angle_states: [bool; N],
        penalty_term_names: &'static [&'static str],
    ) -> Self {
        Self {
            t: Vec::with_capacity(samples),
            x: Vec::with_capacity(samples),
            u: Vec::with_capacity(samples),
            command: Vec::with_capacity(samples),
            cost: Vec::with_capacity(samples),
            phase: Vec::with_capacity(samples),
            angle_states,
            penalty_term_names,
            penalty_terms: Vec::with_capacity(samples.saturating_mul(penalty_term_names.len())),
            asked: Vec::with_capacity(samples),
            estimate: Vec::new(),
            step_times: Vec::new(),
            at_limit: Vec::with_capacity(samples),
            limits: None,
        }
    }

    /// How smooth each input's command was over the run: sign changes and reversals
    /// per second, the share of time at a limit, the largest jump from one control
    /// period to the next and the total variation ([`InputSmoothness`]).
    pub fn input_smoothness(&self) -> [InputSmoothness; M] {
        core::array::from_fn(|j| {
            let commands: Vec<f64> = self.command.iter().map(|c| c[j]).collect();
            let at_limit: Vec<bool> = self.at_limit.iter().map(|a| a[j]).collect();
            let range = self
                .limits
                .map(|(lo, hi)| hi[j] - lo[j])
                .filter(|r| r.is_finite());
            smoothness::input_smoothness(&self.t, &commands, &at_limit, range)
        })
    }

    /// How many times input `j`'s command changed by more than `size` from one control
    /// period to the next.
    pub fn jumps_over(&self, j: usize, size: f64) -> usize {
        self.command
            .windows(2)
            .filter(|w| (w[1][j] - w[0][j]).abs() > size)
            .count()
    }

    /// The median, 99th percentile and longest of the controller's step times
    /// ([`Trajectory::step_times`]), or `None` for a run that timed none.
    pub fn step_time_summary(&self) -> Option<StepTimes> {
        let mut times = self.step_times.clone();
        times.retain(|t| t.is_finite());
        if times.is_empty() {
            return None;
        }
        times.sort_by(f64::total_cmp);
        let rank =
            |q: f64| times[((q * times.len() as f64).ceil() as usize).clamp(1, times.len()) - 1];
        Some(StepTimes {
            steps: times.len(),
            median: rank(0.5),
            p99: rank(0.99),
            max: times[times.len() - 1],
        })
    }

    /// Whether a limit cut the law's input at some time (`asked` ≠ `command`).
    pub fn limited(&self) -> bool {
        self.asked.iter().zip(&self.command).any(|(a, c)| a != c)
    }

    /// Whether every sample carries the controller's estimate.
    pub fn estimated(&self) -> bool {
        !self.t.is_empty() && self.estimate.len() == self.t.len()
    }

    /// The recorded series of the penalty term `name`, one value per sample; `None` if
    /// no such term was recorded.
    pub fn penalty_term(&self, name: &str) -> Option<Vec<f64>> {
        let width = self.penalty_term_names.len();
        let k = self.penalty_term_names.iter().position(|n| *n == name)?;
        Some(
            self.penalty_terms
                .iter()
                .skip(k)
                .step_by(width)
                .copied()
                .collect(),
        )
    }

    /// J at the end of the run.
    pub fn final_cost(&self) -> f64 {
        self.cost.last().copied().unwrap_or(0.0)
    }

    /// The largest |u_j| over the run, per input.
    pub fn peak_input(&self) -> SVector<f64, M> {
        self.u.iter().fold(SVector::zeros(), |acc, u| {
            acc.zip_map(u, |a, b| a.max(b.abs()))
        })
    }

    /// The first time from which every later sample satisfies
    /// max_i |x_i − target_i| ≤ `tolerance` (angle states modulo a turn); `None` if
    /// the run never settles.
    pub fn settling_time(&self, target: &SVector<f64, N>, tolerance: f64) -> Option<f64> {
        let outside = |x: &SVector<f64, N>| {
            crate::angles::state_error(x, target, &self.angle_states).amax() > tolerance
        };
        match self.x.iter().rposition(outside) {
            None => self.t.first().copied(),
            Some(k) if k + 1 < self.t.len() => Some(self.t[k + 1]),
            Some(_) => None,
        }
    }

    /// Writes the run as CSV: a header `t,<states>,<inputs>,J,phase`, one column
    /// `g_<name>` per recorded penalty term, then, when the controller had an estimate,
    /// `<state>_est` and `<state>_sd` per state (the estimate and its standard
    /// deviation), and when a limit cut the law's input, `<input>_asked` per input (what
    /// the law asked for); then one row per sample.
    ///
    /// Hand-written rather than with the `csv` crate: the columns are plain numbers and
    /// names without separators, so no quoting is ever needed.
    pub fn write_csv<W: Write>(
        &self,
        mut out: W,
        state_names: &[&str; N],
        input_names: &[&str; M],
    ) -> std::io::Result<()> {
        let mut header = vec!["t".to_string()];
        header.extend(state_names.iter().map(|s| s.to_string()));
        header.extend(input_names.iter().map(|s| s.to_string()));
        header.push("J".into());
        header.push("phase".into());
        header.extend(self.penalty_term_names.iter().map(|n| format!("g_{n}")));
        let (estimated, limited) = (self.estimated(), self.limited());
        if estimated {
            header.extend(state_names.iter().map(|s| format!("{s}_est")));
            header.extend(state_names.iter().map(|s| format!("{s}_sd")));
        }
        if limited {
            header.extend(input_names.iter().map(|s| format!("{s}_asked")));
        }
        writeln!(out, "{}", header.join(","))?;
        let width = self.penalty_term_names.len();
        for k in 0..self.t.len() {
            write!(out, "{}", self.t[k])?;
            for v in self.x[k].iter().chain(self.u[k].iter()) {
                write!(out, ",{v}")?;
            }
            let phase = self.phase.get(k).copied().unwrap_or(0);
            write!(out, ",{},{phase}", self.cost[k])?;
            for v in self.penalty_terms.iter().skip(k * width).take(width) {
                write!(out, ",{v}")?;
            }
            if estimated {
                let e = &self.estimate[k];
                for v in e.mean.iter().chain(e.std_dev.iter()) {
                    write!(out, ",{v}")?;
                }
            }
            if limited {
                for v in self.asked[k].iter() {
                    write!(out, ",{v}")?;
                }
            }
            writeln!(out)?;
        }
        Ok(())
    }
}
