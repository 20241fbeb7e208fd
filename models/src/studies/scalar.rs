//! The scalar plant of §2.5 as a study: one run, FLOP against LQR, a campaign over
//! the initial state, Δτ tuned.

use std::collections::BTreeMap;

use flop_runtime::{
    lqr_design, simulate_with, Controller, CostSpec, FlopController, FlopError, Perturbations,
    Plant, SMatrix, SVector, SensorNoise, SimConfig, Trajectory,
};
use flop_studies::output::{fixed, shortest};
use flop_studies::{
    About, CampaignPlan, Knob, Limit, Metric, Outcome, Output, RunSeed, ScenarioInfo, Series,
    Setting, Study, StudyError, TunePlan, Worse,
};
use rand::Rng;
use serde::{Deserialize, Serialize};

use super::timing;
use crate::say;
use crate::scalar::{self, ScalarTanh};

/// The scalar plant's study.
#[derive(Clone, Copy, Debug, Default)]
pub struct ScalarStudy;

/// A scalar scenario: the run's settings, every one a key of its file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScalarScenario {
    /// The initial state x0.
    pub initial_state: f64,
    /// The target x_T.
    pub target: f64,
    /// The run's length (s).
    pub horizon: f64,
    /// The integrator's step (s).
    pub step: f64,
    /// The control period (s), a whole multiple of the step.
    pub control_period: f64,
    /// The lower input limit.
    pub u_min: f64,
    /// The upper input limit.
    pub u_max: f64,
    /// Q.
    pub q: f64,
    /// R.
    pub r: f64,
    /// S, the weight on the state's rate (eq 97; 0 for eq 84).
    pub s: f64,
    /// Δτ (s).
    pub dtau: f64,
    /// The sensor noise's standard deviation (0 for none).
    pub noise_std: f64,
    /// The noise generator's seed.
    pub seed: u64,
    /// The actuator's time constant τ (s; 0 for an ideal actuator).
    pub actuator_lag: f64,
    /// The plant's parameters by name (it has none).
    pub params: BTreeMap<String, f64>,
}

/// The range the campaign draws x0 from.
pub const SWEEP_X0: (f64, f64) = (-2.5, 0.5);

const PLANTS: [flop_studies::PlantInfo; 1] = [flop_studies::plant_info!(
    ScalarTanh,
    include_str!("../scalar.rs")
)];

const SCENARIOS: [ScenarioInfo; 1] = [ScenarioInfo {
    name: "default",
    about: "x0 = −1 to x_T = 1, FLOP with the g0 of eq 45",
}];

const ABOUT: About = About {
    name: "scalar",
    title: "the scalar plant ẋ = x·tanh(x) + u",
    section: "§2.5",
    plants: &PLANTS,
    scenarios: &SCENARIOS,
};

const LIMITS: [Limit; 14] = [
    timing::TIMING_LIMITS[0],
    timing::TIMING_LIMITS[1],
    timing::TIMING_LIMITS[2],
    timing::TIMING_LIMITS[3],
    Limit::within("initial_state", -1e6, 1e6, "the initial state"),
    Limit::within("target", -1e6, 1e6, "the target"),
    Limit::within("u_min", -1e9, 1e9, "the lower input limit"),
    Limit::within("u_max", -1e9, 1e9, "the upper input limit"),
    Limit::within("q", 0.0, 1e12, "Q"),
    Limit::above("r", 0.0, 1e12, "R, positive definite"),
    Limit::within("s", 0.0, 1e12, "S"),
    Limit::within("noise_std", 0.0, 1e6, "the noise's standard deviation"),
    Limit::within(
        "actuator_lag",
        0.0,
        100.0,
        "s, the actuator's time constant",
    ),
    Limit::within("params", -1e12, 1e12, "the plant's parameters"),
];

const METRICS: [Metric; 8] = flop_studies::with_smoothness![
    Metric {
        key: "J",
        label: "J(T)",
        unit: "",
        decimals: 4,
        worse: Worse::Higher,
    },
    Metric {
        key: "settling_time_s",
        label: "settling time",
        unit: "s",
        decimals: 3,
        worse: Worse::Higher,
    },
    Metric {
        key: "peak_u",
        label: "peak |u|",
        unit: "",
        decimals: 4,
        worse: Worse::Higher,
    },
];

/// The scenario's built-in settings: the §2.5 run with the g0 of eq 45. No input
/// limit (a limit of 10⁹ is never reached).
pub fn defaults() -> ScalarScenario {
    let cost = ScalarTanh::default_cost();
    ScalarScenario {
        initial_state: scalar::X0,
        target: cost.target[0],
        horizon: scalar::HORIZON,
        step: scalar::STEP,
        control_period: scalar::STEP,
        u_min: -1e9,
        u_max: 1e9,
        q: cost.q[(0, 0)],
        r: cost.r[(0, 0)],
        s: cost.s[(0, 0)],
        dtau: -1.0 / scalar::g0(),
        noise_std: 0.0,
        seed: 0,
        actuator_lag: 0.0,
        params: timing::params_of(&ScalarTanh::default()),
    }
}

fn cost_of(s: &ScalarScenario) -> CostSpec<1, 1> {
    let mut cost = ScalarTanh::default_cost();
    cost.target = SVector::from([s.target]);
    cost.q = SMatrix::from([[s.q]]);
    cost.r = SMatrix::from([[s.r]]);
    cost.dtau = s.dtau;
    cost.s = SMatrix::from([[s.s]]);
    cost
}

/// Which controller a run uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Law {
    /// FLOP (eq 84) with the scenario's Δτ.
    Flop,
    /// LQR linearised at the target.
    Lqr,
}

/// Simulates the scenario under `law`.
pub fn simulate(s: &ScalarScenario, law: Law) -> Result<Trajectory<1, 1>, StudyError> {
    let mut plant = ScalarTanh::default();
    timing::apply_params::<ScalarTanh>(&s.params, &mut plant.params);
    let cost = cost_of(s);
    let config = SimConfig {
        control_period: s.control_period,
        u_min: SVector::from([s.u_min]),
        u_max: SVector::from([s.u_max]),
        ..SimConfig::new(s.horizon, s.step)
    };
    let extras = Perturbations {
        actuator_lag: SVector::from([s.actuator_lag]),
        noise: (s.noise_std > 0.0).then(|| SensorNoise {
            std_dev: SVector::from([s.noise_std]),
            seed: s.seed,
        }),
        ..Perturbations::default()
    };
    let mut flop = FlopController::new(plant, cost).map_err(StudyError::run)?;
    let u_t = *flop.target_input();
    let mut lqr;
    let mut controller: &mut dyn Controller<1, 1, Error = FlopError> = match law {
        Law::Flop => &mut flop,
        Law::Lqr => {
            lqr = lqr_design(&plant, &cost)
                .map_err(StudyError::run)?
                .controller;
            &mut lqr
        }
    };
    simulate_with(
        &plant,
        &mut controller,
        SVector::from([s.initial_state]),
        &cost,
        &u_t,
        &config,
        &extras,
    )
    .map_err(|f| StudyError::run(f.error))
}

/// J(T), the settling time (into 2 % of |x0 − x_T| for good; `None` if never) and the
/// peak |u| of a run.
pub fn figures(s: &ScalarScenario, traj: &Trajectory<1, 1>) -> (f64, Option<f64>, f64) {
    let band = scalar::SETTLING_FRACTION * (s.initial_state - s.target).abs();
    (
        traj.final_cost(),
        traj.settling_time(&SVector::from([s.target]), band),
        traj.peak_input()[0],
    )
}

fn settle_text(t: Option<f64>) -> String {
    t.map_or("never".to_string(), |t| format!("{t:.3}"))
}

/// Stages the plots of x(t) and u(t) of `runs` as `{prefix}x.svg` and `{prefix}u.svg`.
pub fn stage_plots(
    out: &mut Output,
    prefix: &str,
    runs: &[(&str, &Trajectory<1, 1>)],
) -> Result<(), StudyError> {
    for (axis, pick) in [("x", 0usize), ("u", 1)] {
        let series: Vec<Series> = runs
            .iter()
            .map(|(label, t)| Series {
                label,
                points: t
                    .t
                    .iter()
                    .zip(t.x.iter().zip(&t.u))
                    .map(|(&time, (x, u))| (time, if pick == 0 { x[0] } else { u[0] }))
                    .collect(),
            })
            .collect();
        out.chart(
            &format!("{prefix}{axis}.svg"),
            (
                &format!("scalar plant (thesis §2.5): {axis}(t)"),
                "t [s]",
                axis,
            ),
            &series,
        )?;
    }
    Ok(())
}

impl Study for ScalarStudy {
    type Scenario = ScalarScenario;

    fn about(&self) -> &About {
        &ABOUT
    }

    fn scenario(&self, name: &str) -> Option<ScalarScenario> {
        (name == "default").then(defaults)
    }

    fn quick(&self, _: &Self::Scenario) -> &'static str {
        "horizon = 0.5\n"
    }

    fn limits(&self) -> &[Limit] {
        &LIMITS
    }

    fn check(&self, s: &ScalarScenario) -> Result<(), Setting> {
        timing::check_timing(s.horizon, s.step, s.control_period)?;
        timing::check_input_limits(&[s.u_min], &[s.u_max])
    }

    fn run(&self, s: &ScalarScenario, out: &mut Output) -> Result<(), StudyError> {
        let traj = simulate(s, Law::Flop)?;
        let (j, settle, peak) = figures(s, &traj);
        out.trajectory::<ScalarTanh, 1, 1>("run.csv", &traj)?;
        stage_plots(out, "run_", &[("FLOP", &traj)])?;
        say!(
            "scalar (thesis §2.5): x0 = {}, x_T = {}, dtau = {}, horizon {} s",
            shortest(s.initial_state),
            shortest(s.target),
            fixed(s.dtau, 6),
            shortest(s.horizon)
        );
        say!("{:>10} {:>12} {:>10}", "J(T)", "settle [s]", "peak |u|");
        say!(
            "{:>10} {:>12} {:>10}",
            fixed(j, 5),
            settle_text(settle),
            fixed(peak, 4)
        );
        Ok(())
    }

    fn baseline(&self, _: &ScalarScenario) -> Result<&'static str, String> {
        Ok("LQR linearised at the target")
    }

    fn compare(&self, s: &ScalarScenario, out: &mut Output) -> Result<(), StudyError> {
        let flop = simulate(s, Law::Flop)?;
        let lqr = simulate(s, Law::Lqr)?;
        out.trajectory::<ScalarTanh, 1, 1>("compare_flop.csv", &flop)?;
        out.trajectory::<ScalarTanh, 1, 1>("compare_lqr.csv", &lqr)?;
        stage_plots(out, "compare_", &[("FLOP", &flop), ("LQR", &lqr)])?;
        say!(
            "scalar (thesis §2.5): x0 = {}, x_T = {}, horizon {} s",
            shortest(s.initial_state),
            shortest(s.target),
            shortest(s.horizon)
        );
        say!(
            "{:<22} {:>10} {:>12} {:>10}",
            "controller",
            "J(T)",
            "settle [s]",
            "peak |u|"
        );
        for (name, t) in [
            (format!("FLOP dtau = {}", fixed(s.dtau, 4)), &flop),
            ("LQR at x_T".to_string(), &lqr),
        ] {
            let (j, settle, peak) = figures(s, t);
            say!(
                "{name:<22} {:>10} {:>12} {:>10}",
                fixed(j, 5),
                settle_text(settle),
                fixed(peak, 4)
            );
        }
        Ok(())
    }

    fn campaign(&self, _: &ScalarScenario) -> Result<CampaignPlan, String> {
        Ok(CampaignPlan {
            draws: format!(
                "x0 uniform in [{}, {}]; the rest as the scenario",
                SWEEP_X0.0, SWEEP_X0.1
            ),
            success: "x settles into 2 % of |x0 − x_T| around the target and stays".into(),
            metrics: &METRICS,
            rank_by: 0,
            tuning_seeds: None,
            default_runs: 1000,
        })
    }

    fn draw(&self, s: &ScalarScenario, run: RunSeed) -> ScalarScenario {
        let mut rng = run.rng();
        ScalarScenario {
            initial_state: rng.gen_range(SWEEP_X0.0..=SWEEP_X0.1),
            seed: run.noise_seed(),
            ..s.clone()
        }
    }

    fn outcome(&self, s: &ScalarScenario) -> Result<Outcome, StudyError> {
        let traj = simulate(s, Law::Flop)?;
        let (j, settle, peak) = figures(s, &traj);
        Ok(Outcome {
            success: settle.is_some(),
            verdict: if settle.is_some() {
                "settled"
            } else {
                "not settled"
            },
            values: flop_studies::smoothness::appended(vec![Some(j), settle, Some(peak)], &traj),
        })
    }

    fn tuning(&self, _: &ScalarScenario) -> Result<TunePlan, String> {
        Ok(TunePlan {
            knobs: vec![Knob {
                key: "dtau",
                min: 1e-3,
                max: 1e3,
                log: true,
            }],
            score: "J(T) of the run, among runs that settle".into(),
        })
    }

    fn score(&self, s: &ScalarScenario) -> Result<Option<f64>, StudyError> {
        let traj = simulate(s, Law::Flop)?;
        Ok(match figures(s, &traj) {
            (j, Some(_), _) => Some(j),
            _ => None,
        })
    }
}
