//! How smooth a run's inputs were: what an actuator would have had to follow. A
//! summary metric (a miss distance, a speed held to ±0.03 m/s) says nothing about a
//! torque that changes sign 150 times a second behind it; these figures do.
//!
//! All of them are taken on the controller's command after saturation
//! ([`Trajectory::command`](super::Trajectory::command)), which is held between control
//! instants, so a change between two samples is a change from one control period to
//! the next.

use nalgebra::SVector;

/// The share of an input's range (or, where it has no finite range, of the largest
/// |command| of the run) a command must move before a change of sign or of direction
/// counts: a hysteresis, so that the last bits of a command at rest, or an estimate's
/// noise of a few parts in a thousand, are not counted as chattering.
pub const HYSTERESIS_SHARE: f64 = 0.01;

/// How one input's command moved over a run ([`input_smoothness`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputSmoothness {
    /// The run's length, in seconds.
    pub duration: f64,
    /// Changes of sign of the command per second: a crossing from above
    /// +h to below −h or back, h the hysteresis ([`HYSTERESIS_SHARE`]).
    pub sign_changes_per_s: f64,
    /// Changes of direction of the command per second: a turn after it moved by more
    /// than h one way (a throttle that never changes sign can still chatter).
    pub reversals_per_s: f64,
    /// The share of the run's samples at which the command sat at a limit (within
    /// 1e-9 of the limit's size), 0 to 1.
    pub share_at_limit: f64,
    /// The largest change of the command from one control period to the next.
    pub largest_jump: f64,
    /// How many changes from one control period to the next exceeded a quarter of
    /// the range (0 without a finite range).
    pub quarter_range_jumps: usize,
    /// The sum of the command's changes' sizes over the run.
    pub total_variation: f64,
    /// The widest range the command was held within (upper limit − lower limit),
    /// `None` where a limit is infinite.
    pub range: Option<f64>,
}

impl InputSmoothness {
    /// The largest jump as a share of the range, 0 to 1 (`None` without a finite
    /// range).
    pub fn largest_jump_share(&self) -> Option<f64> {
        self.range
            .filter(|r| *r > 0.0)
            .map(|r| self.largest_jump / r)
    }

    /// The total variation per second.
    pub fn variation_per_s(&self) -> f64 {
        per_second(self.total_variation, self.duration)
    }
}

impl core::fmt::Display for InputSmoothness {
    /// `176 sign changes/s, 180 reversals/s, 96.1 % at a limit, largest jump 1.8e3
    /// (100 % of its range; 2999 over a quarter of it), total variation 2.1e5 (3.5e4/s)`.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "{} sign changes/s, {} reversals/s, {:.1} % at a limit, largest jump {}",
            significant(self.sign_changes_per_s),
            significant(self.reversals_per_s),
            100.0 * self.share_at_limit,
            significant(self.largest_jump)
        )?;
        if let Some(share) = self.largest_jump_share() {
            write!(
                f,
                " ({:.0} % of its range; {} over a quarter of it)",
                100.0 * share,
                self.quarter_range_jumps
            )?;
        }
        write!(
            f,
            ", total variation {} ({}/s)",
            significant(self.total_variation),
            significant(self.variation_per_s())
        )
    }
}

/// `x` to three significant digits, without an exponent between 0.001 and 100,000.
fn significant(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor();
    if (-3.0..5.0).contains(&magnitude) {
        let decimals = (2.0 - magnitude).max(0.0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.2e}")
    }
}

fn per_second(count: f64, duration: f64) -> f64 {
    if duration > 0.0 {
        count / duration
    } else {
        0.0
    }
}

/// Whether `value` sits at the lower or upper limit of `limits` for input `j`.
pub fn at_limit<const M: usize>(
    value: f64,
    limits: &(SVector<f64, M>, SVector<f64, M>),
    j: usize,
) -> bool {
    let near =
        |limit: f64| limit.is_finite() && (value - limit).abs() <= 1e-9 * limit.abs().max(1.0);
    near(limits.0[j]) || near(limits.1[j])
}

/// The smoothness of one input over a run: `times` the samples' times, `commands` the
/// command at each, `at_limit` whether it sat at a limit there, `range` the width of
/// the box it was held in (`None` if unbounded). Slices of unequal length are read to
/// the shortest.
pub fn input_smoothness(
    times: &[f64],
    commands: &[f64],
    at_limit: &[bool],
    range: Option<f64>,
) -> InputSmoothness {
    let samples = times.len().min(commands.len());
    let (times, commands) = (&times[..samples], &commands[..samples]);
    let duration = match (times.first(), times.last()) {
        (Some(a), Some(b)) => b - a,
        _ => 0.0,
    };
    let scale = match range {
        Some(r) if r > 0.0 => r,
        _ => commands.iter().fold(0.0f64, |m, c| m.max(c.abs())),
    };
    let h = HYSTERESIS_SHARE * scale;
    let mut sign_changes = 0usize;
    let mut reversals = 0usize;
    let mut sign = 0i8;
    // The direction of the last move larger than h, and the extreme since.
    let mut direction = 0i8;
    let mut extreme = commands.first().copied().unwrap_or(0.0);
    let mut largest_jump = 0.0f64;
    let mut quarter_range_jumps = 0;
    let quarter = range
        .filter(|r| *r > 0.0)
        .map_or(f64::INFINITY, |r| r / 4.0);
    let mut total_variation = 0.0;
    for (k, &c) in commands.iter().enumerate() {
        if h > 0.0 {
            let s = if c > h {
                1
            } else if c < -h {
                -1
            } else {
                0
            };
            if s != 0 {
                if sign != 0 && s != sign {
                    sign_changes += 1;
                }
                sign = s;
            }
            match direction {
                1 if c > extreme => extreme = c,
                -1 if c < extreme => extreme = c,
                1 if extreme - c > h => {
                    reversals += 1;
                    direction = -1;
                    extreme = c;
                }
                -1 if c - extreme > h => {
                    reversals += 1;
                    direction = 1;
                    extreme = c;
                }
                0 if (c - extreme).abs() > h => {
                    direction = if c > extreme { 1 } else { -1 };
                    extreme = c;
                }
                _ => {}
            }
        }
        if k > 0 {
            let jump = (c - commands[k - 1]).abs();
            largest_jump = largest_jump.max(jump);
            if jump > quarter {
                quarter_range_jumps += 1;
            }
            total_variation += jump;
        }
    }
    let limited = at_limit.iter().take(samples).filter(|a| **a).count();
    InputSmoothness {
        duration,
        sign_changes_per_s: per_second(sign_changes as f64, duration),
        reversals_per_s: per_second(reversals as f64, duration),
        share_at_limit: if samples > 0 {
            limited as f64 / samples as f64
        } else {
            0.0
        },
        largest_jump,
        quarter_range_jumps,
        total_variation,
        range,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn times(n: usize, dt: f64) -> Vec<f64> {
        (0..n).map(|k| k as f64 * dt).collect()
    }

    #[test]
    fn a_bang_bang_command_is_counted_at_every_flip() {
        // +1, −1, +1, … at 100 Hz for 1 s, limits ±1.
        let t = times(101, 0.01);
        let c: Vec<f64> = (0..101)
            .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let s = input_smoothness(&t, &c, &[true; 101], Some(2.0));
        assert_eq!(s.sign_changes_per_s, 100.0);
        // The first move sets the direction; each later one reverses it.
        assert_eq!(s.reversals_per_s, 99.0);
        assert_eq!(s.share_at_limit, 1.0);
        assert_eq!(s.largest_jump, 2.0);
        assert_eq!(s.largest_jump_share(), Some(1.0));
        assert_eq!(s.quarter_range_jumps, 100);
        assert_eq!(s.total_variation, 200.0);
        assert_eq!(s.variation_per_s(), 200.0);
    }

    #[test]
    fn a_smooth_sine_turns_where_a_sine_turns() {
        // sin(2π t) over 2 s: 3 sign changes (t = 0.5, 1, 1.5; neither the start nor
        // the end at 0 counts), total variation 8.
        let t = times(2001, 0.001);
        let c: Vec<f64> = t
            .iter()
            .map(|t| (2.0 * core::f64::consts::PI * t).sin())
            .collect();
        let s = input_smoothness(&t, &c, &[], None);
        assert_eq!(s.sign_changes_per_s, 1.5);
        // The first move up sets the direction; the turns at 0.25, 0.75, 1.25 and
        // 1.75 s are reversals.
        assert_eq!(s.reversals_per_s, 2.0);
        assert!((s.total_variation - 8.0).abs() < 1e-5);
        assert!((s.largest_jump - 2.0 * core::f64::consts::PI * 1e-3).abs() < 1e-6);
        assert_eq!(s.share_at_limit, 0.0);
        assert_eq!(s.range, None);
    }

    #[test]
    fn noise_below_the_hysteresis_is_not_chattering() {
        // A command at 0.5 of a unit range with ±0.004 of noise: no sign change, no
        // reversal; the jumps and the variation still show it.
        let t = times(1001, 0.001);
        let c: Vec<f64> = (0..1001)
            .map(|k| 0.5 + if k % 2 == 0 { 0.004 } else { -0.004 })
            .collect();
        let s = input_smoothness(&t, &c, &[], Some(1.0));
        assert_eq!((s.sign_changes_per_s, s.reversals_per_s), (0.0, 0.0));
        assert!((s.largest_jump - 0.008).abs() < 1e-12);
        assert!((s.total_variation - 8.0).abs() < 1e-9);
        assert_eq!(s.quarter_range_jumps, 0);
    }

    #[test]
    fn empty_and_constant_runs_give_zeros() {
        let s = input_smoothness(&[], &[], &[], Some(1.0));
        assert_eq!(s.duration, 0.0);
        assert_eq!(s.sign_changes_per_s, 0.0);
        let s = input_smoothness(&[0.0, 1.0], &[0.0, 0.0], &[false, false], None);
        assert_eq!(
            (s.sign_changes_per_s, s.reversals_per_s, s.total_variation),
            (0.0, 0.0, 0.0)
        );
    }

    #[test]
    fn at_a_limit_means_within_a_billionth_of_it() {
        let limits = (
            SVector::<f64, 1>::new(-1500.0),
            SVector::<f64, 1>::new(300.0),
        );
        assert!(at_limit(300.0, &limits, 0));
        assert!(at_limit(-1500.0 + 1e-7, &limits, 0));
        assert!(!at_limit(299.99, &limits, 0));
        let open = (
            SVector::<f64, 1>::new(f64::NEG_INFINITY),
            SVector::<f64, 1>::new(f64::INFINITY),
        );
        assert!(!at_limit(1e300, &open, 0));
    }

    #[test]
    fn figures_print_to_three_digits() {
        assert_eq!(significant(176.4), "176");
        assert_eq!(significant(0.01234), "0.0123");
        assert_eq!(significant(212_345.0), "2.12e5");
        assert_eq!(significant(0.0), "0");
    }
}
