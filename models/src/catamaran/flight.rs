//! Flying a mission ([`super::mission::Mission`]) with either pilot: FLOP with the
//! ships' bumps set by the supervisor, or the line-of-sight baseline
//! ([`super::baseline`]). The craft is [`environment`], in the current and the wind; the
//! controllers see its true state.

use flop_runtime::supervised::Supervised;
use flop_runtime::{simulate, FlopController, InputLinearisation, Plant, SVector};

use super::baseline::LineOfSight;
use super::mission::{
    config, environment, measure, plant, supervise, Mission, MissionError, MissionOutcome, N,
};
use super::plant::Catamaran;
use crate::catamaran::S;

/// Who steers the craft.
#[derive(Clone, Debug, PartialEq)]
pub enum Pilot {
    /// FLOP with the plant's penalties, the ships' bumps set by [`Mission::term`].
    Flop,
    /// The baseline: line-of-sight guidance along a route planned round the ships, with
    /// PID heading and PI speed loops ([`super::baseline`]).
    LineOfSight(LineOfSight),
}

/// Runs `mission` under FLOP, once [`Mission::check`] accepts it.
pub fn run(mission: &Mission) -> Result<MissionOutcome, MissionError> {
    run_with(mission, &Pilot::Flop)
}

/// Runs `mission` with `pilot` steering, once [`Mission::check`] accepts it: the craft
/// is [`environment`], in the current and the wind; the controller sees its true state.
pub fn run_with(mission: &Mission, pilot: &Pilot) -> Result<MissionOutcome, MissionError> {
    mission.check()?;
    let truth = environment(mission);
    let sim = config(mission.horizon);
    let mut x0 = SVector::<f64, N>::zeros();
    (x0[S.x_pos], x0[S.y_pos], x0[S.psi]) =
        (mission.start.0, mission.start.1, mission.start_heading);
    let cost = Catamaran::default_cost();
    let trajectory = match pilot {
        Pilot::Flop => {
            let at_start = MissionError::Controller;
            let mut controller = FlopController::with_input_reference(
                plant(mission),
                cost,
                InputLinearisation::EveryStep,
                SVector::zeros(),
            )
            .map_err(at_start)?;
            controller
                .set_input_limits(sim.u_min, sim.u_max)
                .map_err(at_start)?;
            let mut supervised = Supervised::new(controller, |t, x: &SVector<f64, N>, c| {
                supervise(mission, t, x, c)
            });
            simulate(&truth, &mut supervised, x0, &cost, &SVector::zeros(), &sim)
                .map_err(|failure| MissionError::from(failure.error))?
        }
        Pilot::LineOfSight(settings) => {
            let mut baseline = settings.pilot(mission)?;
            simulate(&truth, &mut baseline, x0, &cost, &SVector::zeros(), &sim)
                .map_err(|failure| MissionError::from(failure.error))?
        }
    };
    Ok(measure(mission, trajectory))
}
