//! The searches of §3.7: the hairpin's plan, and the rule carried to a circuit, by
//! argmin's Nelder-Mead; and the plans they found.

use super::manoeuvres::LapTuning;
use super::plan::{CornerPlan, Plan, Rule};
use super::run::{drive, LapOutcome, RUN_OUT};
use super::{LapError, TRACK_WIDTH};
#[cfg(feature = "studies")]
use crate::car::track::Track;

/// The hairpin study's start: straight running at this speed (m/s), 200 m before the
/// turn.
pub const HAIRPIN_START_SPEED: f64 = 30.0;

/// The length of a hairpin run (s): enough for the slowest plan the search tries.
pub const HAIRPIN_HORIZON: f64 = 40.0;

/// What the search scores a plan that leaves the track or does not finish (s): more
/// than any finishing run, and more the further out it went, so that the simplex
/// moves back towards the track.
pub fn hairpin_score(outcome: &LapOutcome) -> f64 {
    match outcome.crossings.first() {
        Some(&time) if outcome.stayed_on_track() => time,
        Some(&time) => 100.0 + time + 10.0 * outcome.worst_outside,
        None => 1000.0 + 10.0 * outcome.worst_outside.min(50.0),
    }
}

/// A hairpin run of `plan` (the thesis's 180° turn, [`crate::car::track::hairpin`]), from
/// [`HAIRPIN_START_SPEED`].
pub fn hairpin_run(tuning: &LapTuning, plan: &CornerPlan) -> Result<LapOutcome, LapError> {
    let track = crate::car::track::hairpin(TRACK_WIDTH, RUN_OUT)?;
    let plan = Plan::new(&track, tuning, &[*plan])?;
    drive(
        &track,
        &plan,
        tuning,
        HAIRPIN_START_SPEED,
        1,
        HAIRPIN_HORIZON,
    )
}

/// A search's result: where it started and the best it found, with their scores (s),
/// and the runs it made.
#[derive(Clone, Debug)]
pub struct Optimised<T> {
    /// The start and its score.
    pub start: (T, f64),
    /// The best found and its score.
    pub best: (T, f64),
    /// Runs made.
    pub evaluations: usize,
}

/// argmin's Nelder-Mead on `score` from `x0`, the first simplex `x0` and `x0` plus each
/// of `steps` along its axis, for at most `iterations` iterations.
#[cfg(feature = "studies")]
fn nelder_mead(
    score: &dyn Fn(&[f64]) -> f64,
    x0: Vec<f64>,
    steps: &[f64],
    iterations: u64,
) -> Result<(Vec<f64>, f64, usize), LapError> {
    use argmin::core::{CostFunction, Executor, State};
    use argmin::solver::neldermead::NelderMead;

    struct Objective<'a> {
        score: &'a dyn Fn(&[f64]) -> f64,
        evaluations: &'a std::cell::Cell<usize>,
    }
    impl CostFunction for Objective<'_> {
        type Param = Vec<f64>;
        type Output = f64;
        fn cost(&self, p: &Vec<f64>) -> Result<f64, argmin::core::Error> {
            self.evaluations.set(self.evaluations.get() + 1);
            Ok((self.score)(p))
        }
    }
    let evaluations = std::cell::Cell::new(0);
    let mut simplex = vec![x0.clone()];
    for (i, step) in steps.iter().enumerate() {
        let mut vertex = x0.clone();
        vertex[i] += step;
        simplex.push(vertex);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-3)
        .map_err(|e| LapError::Search(e.to_string()))?;
    let objective = Objective {
        score,
        evaluations: &evaluations,
    };
    let result = Executor::new(objective, solver)
        .configure(|state| state.max_iters(iterations))
        .run()
        .map_err(|e| LapError::Search(e.to_string()))?;
    let state = result.state();
    let best = state.get_best_param().cloned().unwrap_or(x0);
    Ok((best, state.get_best_cost(), evaluations.get()))
}

/// The switching points of the hairpin's manoeuvres that minimise the time to the end
/// of its exit straight on the track: Nelder-Mead over (braking point, corner speed,
/// steering point, acceleration point) from `start`, for at most `iterations`
/// iterations. A run that leaves the track scores by [`hairpin_score`]: the thesis
/// discards such combinations; a score that grows with the distance out lets the
/// simplex find its way back. The acceleration point is clamped to the corner and the
/// speed to 5-60 m/s.
#[cfg(feature = "studies")]
pub fn optimise_hairpin(
    tuning: &LapTuning,
    start: CornerPlan,
    iterations: u64,
) -> Result<Optimised<CornerPlan>, LapError> {
    let plan_of = |p: &[f64]| CornerPlan {
        brake: p[0],
        speed: p[1].clamp(5.0, 60.0),
        steer: p[2],
        accelerate: p[3].clamp(0.0, 1.0),
    };
    let score = |p: &[f64]| {
        hairpin_run(tuning, &plan_of(p)).map_or(2000.0, |outcome| hairpin_score(&outcome))
    };
    let x0 = vec![start.brake, start.speed, start.steer, start.accelerate];
    let start_score = score(&x0);
    let (best, best_score, evaluations) =
        nelder_mead(&score, x0, &[20.0, 1.5, 8.0, 0.2], iterations)?;
    Ok(Optimised {
        start: (start, start_score),
        best: (plan_of(&best), best_score),
        evaluations: evaluations + 1,
    })
}

/// The score of a lap run: its first lap's time (s) when it stayed on the track, and
/// as [`hairpin_score`] otherwise.
pub fn lap_score(outcome: &LapOutcome) -> f64 {
    hairpin_score(outcome)
}

/// The [`Rule`] that minimises the first lap's time round `track` from a flying start
/// at `start_speed` m/s, on the track: Nelder-Mead from `start` (the hairpin's optimum
/// carried over, [`Rule::from_corner`]), for at most `iterations` iterations; the
/// speed fraction clamped to 0.3-1.2 and the acceleration point to the corner.
#[cfg(feature = "studies")]
pub fn optimise_rule(
    track: &Track,
    tuning: &LapTuning,
    start: Rule,
    start_speed: f64,
    iterations: u64,
) -> Result<Optimised<Rule>, LapError> {
    let rule_of = |p: &[f64]| Rule {
        speed_fraction: p[0].clamp(0.3, 1.2),
        brake_margin: p[1],
        steer_lead: p[2],
        accelerate: p[3].clamp(0.0, 1.0),
    };
    let horizon = 2.0 * track.length() / 20.0;
    let score = |p: &[f64]| {
        rule_of(p)
            .plan(track, tuning, start_speed)
            .and_then(|plan| drive(track, &plan, tuning, start_speed, 1, horizon))
            .map_or(2000.0, |outcome| lap_score(&outcome))
    };
    let x0 = vec![
        start.speed_fraction,
        start.brake_margin,
        start.steer_lead,
        start.accelerate,
    ];
    let start_score = score(&x0);
    let (best, best_score, evaluations) =
        nelder_mead(&score, x0, &[0.08, 15.0, 0.05, 0.2], iterations)?;
    Ok(Optimised {
        start: (start, start_score),
        best: (rule_of(&best), best_score),
        evaluations: evaluations + 1,
    })
}

/// The hairpin search's start: brake 50 m before the turn to 28 m/s (the corner's
/// steady limit, 28.2 m/s), steer from 10 m before it, accelerate from 30 % of it.
pub const HAIRPIN_START_PLAN: CornerPlan = CornerPlan {
    brake: 50.0,
    speed: 28.0,
    steer: 10.0,
    accelerate: 0.3,
};

/// The hairpin's plan [`optimise_hairpin`] found from [`HAIRPIN_START_PLAN`] (200
/// iterations, 139 runs): brake late and briefly, towards a low speed, and accelerate
/// almost from the entry, the steering manoeuvre and the acceleration overlapping
/// through the whole turn (as the thesis's Fig 47 overlaps them from the middle).
pub const HAIRPIN_OPTIMUM: CornerPlan = CornerPlan {
    brake: 27.437397757730245,
    speed: 17.429068791656075,
    steer: 7.314895264414314,
    accelerate: 0.021523053744202887,
};

/// The flying start of the Monza search's laps (m/s): about the speed at which the
/// car crosses the line.
pub const MONZA_FLYING_START: f64 = 36.0;

/// The start of the ten-lap run (m/s), below the line speed of the later laps, as the
/// thesis's first lap was (~1752).
pub const MONZA_START_SPEED: f64 = 20.0;

/// The laps of the Monza run.
pub const MONZA_LAPS: usize = 10;

/// The rule [`optimise_rule`] found on Monza (60 iterations, 96 laps, from
/// [`MONZA_FLYING_START`]), starting from the hairpin's optimum carried over by
/// [`Rule::from_corner`] (which left the track: speed fraction 0.62, braking 38 m late,
/// steering 0.073 m before the entry per metre of radius, accelerating from 2 %).
pub const MONZA_RULE: Rule = Rule {
    speed_fraction: 0.9200175316827057,
    brake_margin: -3.4416558030803057,
    steer_lead: 0.029857901172334333,
    accelerate: 0.09378430494771149,
};
