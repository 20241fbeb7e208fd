//! Flying a landing burn ([`super::landing::Landing`]) to touchdown with either pilot:
//! FLOP with the guided attitude, or the baseline ([`super::baseline`]). The stage flown
//! is [`flown`]; the controllers' model is the nominal [`plant`].

use flop_runtime::supervised::Supervised;
use flop_runtime::{
    simulate_into, Controller, FlopController, FlopError, InputLinearisation, Plant, SVector,
    Trajectory,
};

use super::baseline::{Hoverslam, HoverslamPilot};
use super::guidance::guided_attitude;
use super::landing::{
    config, flown, measure, plant, start, Landing, LandingError, Touchdown, UntilTouchdown,
    MIN_THROTTLE, STEP,
};
use super::{M, N};
use crate::rigid_bodies::Rocket;

/// Who flies a landing.
#[derive(Clone, Debug, PartialEq)]
pub enum Pilot {
    /// FLOP with the guided attitude, tuned by the landing's [`super::landing::LandingTuning`].
    Flop,
    /// The baseline: the hoverslam throttle law and a PD attitude loop
    /// ([`super::baseline`]), with the same guidance.
    Hoverslam(Hoverslam),
}

/// Flies `landing` under FLOP, once [`Landing::check`] accepts it, to touchdown; `None`
/// inside the result when the stage never reached the pad within the horizon. The
/// stage flown is [`flown`]; the controller's model is the nominal [`plant`].
pub fn run(landing: &Landing) -> Result<Option<Touchdown>, LandingError> {
    run_with(landing, &Pilot::Flop)
}

/// Flies `landing` with `pilot` ([`run`]).
pub fn run_with(landing: &Landing, pilot: &Pilot) -> Result<Option<Touchdown>, LandingError> {
    landing.check()?;
    let plant = plant(landing);
    let mut cost = Rocket::default_cost();
    cost.dtau = landing.tuning.dtau;
    let (throttle, gimbal, torque) = landing.tuning.input_weights;
    cost.r = flop_runtime::SMatrix::from_diagonal(&SVector::from([
        throttle, gimbal, gimbal, torque, torque, torque, 1.0, 1.0,
    ]));
    let sim = config(landing.horizon);
    let x0 = start(landing);
    let truth = flown(landing);
    let mut recorder = UntilTouchdown {
        plant: &truth,
        trajectory: Trajectory::with_capacity(
            (landing.horizon / STEP) as usize + 2,
            Rocket::ANGLE_STATES,
            &Rocket::PENALTY_TERM_NAMES,
        ),
        down: false,
    };
    let fly = |mut controller: &mut dyn Controller<N, M, Error = LandingError>,
               recorder: &mut UntilTouchdown| {
        simulate_into(
            &truth,
            &mut controller,
            x0,
            &cost,
            &SVector::zeros(),
            &sim,
            &Default::default(),
            recorder,
        )
        .map_err(LandingError::from)
    };
    match pilot {
        Pilot::Flop => {
            let at_start = LandingError::Controller;
            let mut controller = FlopController::with_input_reference(
                plant,
                cost,
                InputLinearisation::EveryStep,
                SVector::from([MIN_THROTTLE, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            )
            .map_err(at_start)?;
            controller
                .set_input_limits(sim.u_min, sim.u_max)
                .map_err(at_start)?;
            let tuning = landing.tuning.clone();
            let guided = Supervised::new(controller, move |_t, x: &SVector<f64, N>, c| {
                let q = guided_attitude(&plant, &tuning, x, (0.0, 0.0));
                c.update_params(|p| (p.qt0, p.qt1, p.qt2, p.qt3) = (q[0], q[1], q[2], q[3]))
            });
            let mut flop = Refused(guided);
            fly(&mut flop, &mut recorder)?;
        }
        Pilot::Hoverslam(settings) => {
            settings.check()?;
            let mut baseline = HoverslamPilot::new(settings.clone(), plant, landing.tuning.clone());
            fly(&mut baseline, &mut recorder)?;
        }
    }
    if !recorder.down {
        return Ok(None);
    }
    Ok(Some(measure(&truth, landing, recorder.trajectory)))
}

/// A controller whose errors are reported as a [`LandingError`], so that both pilots
/// fly through one `dyn Controller`.
struct Refused<C>(C);

impl<C: Controller<N, M, Error = FlopError>> Controller<N, M> for Refused<C> {
    type Error = LandingError;

    fn control(&mut self, t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, LandingError> {
        self.0.control(t, x).map_err(LandingError::Controller)
    }

    fn penalty_terms(&self) -> &'static [&'static str] {
        self.0.penalty_terms()
    }

    fn penalty_term_values(&self, x: &SVector<f64, N>, values: &mut [f64]) {
        self.0.penalty_term_values(x, values)
    }
}
