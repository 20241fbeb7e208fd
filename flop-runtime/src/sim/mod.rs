//! The closed-loop simulator: a controller sampled with zero-order hold, the plant
//! integrated between samples with its own step, input saturation, and the running cost;
//! optionally a first-order actuator lag per input, disturbances on chosen states and
//! seeded sensor noise ([`Perturbations`]). A plant whose parameters differ from the
//! controller's is simply a different `plant` argument: the controller keeps its own.
//!
//! Every sample goes to a [`Recorder`]: a [`Trajectory`] keeps them all (bounded by
//! [`SimConfig::max_samples`], checked before anything is allocated), a closure can
//! stream them, so a long run is possible on purpose ([`simulate_into`]). A run that
//! fails returns the samples up to the failure with the error ([`SimFailure`]).

mod config;
mod perturbations;
pub mod smoothness;
mod trajectory;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use nalgebra::SVector;

pub use config::{CostSource, Integrator, SimConfig, SimError, SimFailure, DEFAULT_MAX_SAMPLES};
pub use perturbations::{Disturbance, DisturbanceKind, Perturbations, SensorNoise};
pub use smoothness::InputSmoothness;
pub use trajectory::{Recorder, Sample, StepTimes, Trajectory, MAX_RECORDED_TERMS};

use crate::controller::Controller;
use crate::plant::{CostSpec, Plant};
use perturbations::perturbed_step;

/// The running-cost integrand ½eᵀQe + ½(u−u_T)ᵀR(u−u_T) + g(x), with the angle states
/// taken within half a turn of the target ([`crate::angles`]): their error the short
/// way round, the penalty on the turn centred on the target.
pub fn running_cost<P: Plant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    cost: &CostSpec<N, M>,
    u_target: &SVector<f64, M>,
    x: &SVector<f64, N>,
    u: &SVector<f64, M>,
) -> f64 {
    let x = crate::angles::near_target(x, &cost.target, &P::ANGLE_STATES);
    let e = x - cost.target;
    let du = u - u_target;
    0.5 * e.dot(&(cost.q * e)) + 0.5 * du.dot(&(cost.r * du)) + plant.penalty(&x)
}

/// One integrator step of ẋ = f(x, u) with u held, together with the running cost.
pub fn step<P: Plant<N, M>, const N: usize, const M: usize>(
    plant: &P,
    integrator: Integrator,
    h: f64,
    x: &SVector<f64, N>,
    u: &SVector<f64, M>,
    running: &dyn Fn(&SVector<f64, N>) -> f64,
) -> (SVector<f64, N>, f64) {
    match integrator {
        Integrator::Euler => (x + plant.dynamics(x, u) * h, running(x) * h),
        Integrator::Rk4 => {
            let k1 = plant.dynamics(x, u);
            let x2 = x + k1 * (h / 2.0);
            let k2 = plant.dynamics(&x2, u);
            let x3 = x + k2 * (h / 2.0);
            let k3 = plant.dynamics(&x3, u);
            let x4 = x + k3 * h;
            let k4 = plant.dynamics(&x4, u);
            let dx = (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            // J is integrated as an extra state with the same stages, so it is as
            // accurate as x.
            let dj =
                (running(x) + 2.0 * running(&x2) + 2.0 * running(&x3) + running(&x4)) * (h / 6.0);
            (x + dx, dj)
        }
    }
}

/// Simulates the closed loop from `x0`. The controller is sampled at t = 0, T, 2T, …
/// (T the control period) and its input, saturated, is held in between. J uses `cost`
/// with `u_target` as the input reference, so that every controller of a comparison is
/// scored against the same cost, or, with [`SimConfig::cost_source`] set to
/// [`CostSource::Controller`], the cost the controller steers by as it changes. On
/// failure, the samples up to it come with the error.
pub fn simulate<P, C, const N: usize, const M: usize>(
    plant: &P,
    controller: &mut C,
    x0: SVector<f64, N>,
    cost: &CostSpec<N, M>,
    u_target: &SVector<f64, M>,
    config: &SimConfig<M>,
) -> Result<Trajectory<N, M>, SimFailure<N, M, C::Error>>
where
    P: Plant<N, M>,
    C: Controller<N, M>,
{
    simulate_with(
        plant,
        controller,
        x0,
        cost,
        u_target,
        config,
        &Perturbations::default(),
    )
}

/// [`simulate`] with actuator lag, disturbances and sensor noise.
pub fn simulate_with<P, C, const N: usize, const M: usize>(
    plant: &P,
    controller: &mut C,
    x0: SVector<f64, N>,
    cost: &CostSpec<N, M>,
    u_target: &SVector<f64, M>,
    config: &SimConfig<M>,
    extras: &Perturbations<N, M>,
) -> Result<Trajectory<N, M>, SimFailure<N, M, C::Error>>
where
    P: Plant<N, M>,
    C: Controller<N, M>,
{
    let refused = |error| SimFailure {
        error,
        partial: Box::default(),
    };
    let samples = config.steps().map_err(refused)?.saturating_add(1);
    if samples > config.max_samples {
        return Err(refused(SimError::TooManySamples {
            samples,
            limit: config.max_samples,
        }));
    }
    let names = controller.penalty_terms();
    let names = &names[..names.len().min(MAX_RECORDED_TERMS)];
    let mut traj = Trajectory::with_capacity(samples, P::ANGLE_STATES, names);
    // One step time per control period.
    let periods = config
        .steps_per_period::<C::Error>()
        .map_or(1, |p| samples / p.max(1) + 1);
    traj.step_times.reserve(periods);
    match simulate_into(
        plant, controller, x0, cost, u_target, config, extras, &mut traj,
    ) {
        Ok(()) => Ok(traj),
        Err(error) => Err(SimFailure {
            error,
            partial: Box::new(traj),
        }),
    }
}

/// The limits the run saturates the input at: the simulator's own, or the
/// controller's (its one input-limit setting) when the simulator's are all ±∞. A
/// controller whose box is not within the simulator's is refused.
fn actuator_limits<E, const M: usize>(
    config: &SimConfig<M>,
    controller: Option<crate::controller::InputBox<M>>,
) -> Result<crate::controller::InputBox<M>, SimError<E>> {
    let unset = config.u_min.iter().all(|&v| v == f64::NEG_INFINITY)
        && config.u_max.iter().all(|&v| v == f64::INFINITY);
    match controller {
        None => Ok((config.u_min, config.u_max)),
        Some(limits) if unset => Ok(limits),
        Some((lo, hi)) => {
            for index in 0..M {
                if !(lo[index] >= config.u_min[index] && hi[index] <= config.u_max[index]) {
                    return Err(SimError::InputLimitsDisagree {
                        index,
                        controller_lower: lo[index],
                        controller_upper: hi[index],
                        lower: config.u_min[index],
                        upper: config.u_max[index],
                    });
                }
            }
            Ok((config.u_min, config.u_max))
        }
    }
}

/// The box a command is held within: the controller's limits within the simulator's.
fn held_box<const M: usize>(
    controller: Option<crate::controller::InputBox<M>>,
    (lo, hi): crate::controller::InputBox<M>,
) -> crate::controller::InputBox<M> {
    match controller {
        None => (lo, hi),
        Some((l, h)) => (l.sup(&lo), h.inf(&hi)),
    }
}

/// The closed loop of [`simulate_with`], each sample handed to `recorder` as it is
/// made (a [`Trajectory`], or a closure that streams or decimates): nothing is
/// allocated per step, and the run's length is bounded only by 2⁵³ steps. A recorder
/// whose [`Recorder::finished`] says so ends the run early. On failure,
/// the recorder holds every sample up to it.
#[allow(clippy::too_many_arguments)]
pub fn simulate_into<P, C, R, const N: usize, const M: usize>(
    plant: &P,
    controller: &mut C,
    x0: SVector<f64, N>,
    cost: &CostSpec<N, M>,
    u_target: &SVector<f64, M>,
    config: &SimConfig<M>,
    extras: &Perturbations<N, M>,
    recorder: &mut R,
) -> Result<(), SimError<C::Error>>
where
    P: Plant<N, M>,
    C: Controller<N, M>,
    R: Recorder<N, M> + ?Sized,
{
    let per_period = config.steps_per_period()?;
    let steps = config.steps()?;
    extras.check()?;
    let (u_min, u_max) = actuator_limits(config, controller.input_limits())?;
    if x0.iter().any(|v| !v.is_finite()) {
        return Err(SimError::Diverged { t: config.start });
    }
    let mut rng = extras.noise.map(|n| ChaCha8Rng::seed_from_u64(n.seed));
    let unit = Normal::new(0.0, 1.0).map_err(|_| SimError::InvalidConfig("noise distribution"))?;
    // An impulse before the run's start belongs to an earlier run.
    let mut impulses_done: Vec<bool> = extras
        .disturbances
        .iter()
        .map(|d| matches!(d.kind, DisturbanceKind::Impulse { time, .. } if time < config.start))
        .collect();
    let term_count = controller.penalty_terms().len().min(MAX_RECORDED_TERMS);
    let mut terms = [0.0; MAX_RECORDED_TERMS];
    let mut x = x0;
    let mut j = 0.0;
    let mut command = SVector::<f64, M>::zeros();
    let mut applied = SVector::<f64, M>::zeros();
    let mut asked = SVector::<f64, M>::zeros();
    let mut estimate = None;
    let mut step_time = None;
    let mut held = held_box(controller.input_limits(), (u_min, u_max));
    // The cost J is scored by: the given one, or the controller's as it changes.
    let mut scoring = (*cost, *u_target);
    for k in 0..=steps {
        let t = config.start + k as f64 * config.step;
        for (done, d) in impulses_done.iter_mut().zip(&extras.disturbances) {
            if let DisturbanceKind::Impulse { time, magnitude } = d.kind {
                if !*done && t >= time {
                    x[d.state] += magnitude;
                    *done = true;
                }
            }
        }
        if k % per_period == 0 && k < steps {
            let mut measured = x;
            if let (Some(rng), Some(noise)) = (rng.as_mut(), extras.noise.as_ref()) {
                for i in 0..N {
                    measured[i] += noise.std_dev[i] * unit.sample(rng);
                }
            }
            let started = std::time::Instant::now();
            let raw = controller.control(t, &measured);
            step_time = Some(started.elapsed().as_secs_f64());
            let raw = raw.map_err(|source| SimError::Controller { t, source })?;
            command = raw.zip_zip_map(&u_min, &u_max, |v, lo, hi| v.max(lo).min(hi));
            // What the law asked for before the controller's own limits; and where
            // only the simulator's acted, the controller's output.
            asked = controller.last_clip().unwrap_or(raw);
            estimate = controller.estimate();
            held = held_box(controller.input_limits(), (u_min, u_max));
            if config.cost_source == CostSource::Controller {
                if let Some(current) = controller.current_cost() {
                    scoring = current;
                }
            }
            for jx in 0..M {
                if !(extras.actuator_lag[jx] > 0.0) {
                    applied[jx] = command[jx];
                }
            }
        }
        if term_count > 0 {
            controller.penalty_term_values(&x, &mut terms[..term_count]);
        }
        recorder.record(&Sample {
            t,
            x,
            u: applied,
            command,
            cost: j,
            phase: controller.phase(),
            penalty_terms: &terms[..term_count],
            asked,
            estimate,
            step_time: step_time.take(),
            limits: held,
        });
        if k == steps || recorder.finished() {
            break;
        }
        let running = |s: &SVector<f64, N>, ua: &SVector<f64, M>| {
            running_cost(plant, &scoring.0, &scoring.1, s, ua)
        };
        let (next, next_applied, dj) = perturbed_step(
            plant,
            extras,
            config.integrator,
            t,
            config.step,
            &x,
            &applied,
            &command,
            &running,
        );
        if next
            .iter()
            .chain(next_applied.iter())
            .any(|v| !v.is_finite())
            || !dj.is_finite()
        {
            return Err(SimError::Diverged { t: t + config.step });
        }
        x = next;
        applied = next_applied;
        j += dj;
    }
    Ok(())
}
