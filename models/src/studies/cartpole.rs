//! The cart-pole swing-up of §2.8 as a study: the thesis's four cases, FLOP against the
//! energy method with an LQR catch, the robustness campaign, Δτ tuned.

use std::collections::BTreeMap;

use flop_runtime::{Disturbance, DisturbanceKind, SMatrix, SVector, SensorNoise, Trajectory};
use flop_studies::output::{fixed, shortest};
use flop_studies::{
    About, CampaignPlan, Knob, Limit, Metric, Outcome, Output, RunSeed, ScenarioInfo, Series,
    Setting, Study, StudyError, TunePlan, TuningSeeds, Worse,
};
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use super::timing;
use crate::cartpole::S;
use crate::cartpole::{
    self, CartPole, CartPoleParams, CartPoleRod, Case, Figures, Law, Pendulum, Run, CAMPAIGN_RANGES,
};
use crate::say;

/// The cart-pole's study.
#[derive(Clone, Copy, Debug, Default)]
pub struct CartPoleStudy;

/// The true plant's masses and length as factors of the controller's model's (case 3
/// draws them; 1 for a plant the controller knows).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthScale {
    /// The cart's mass.
    pub m_cart: f64,
    /// The pendulum's mass.
    pub m_pole: f64,
    /// The pendulum's length.
    pub l: f64,
}

/// Who swings the pendulum up in `run` and `sweep` (`compare` flies FLOP and the
/// energy method whatever this says).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Controller {
    /// FLOP's S-weighted law with the eq 95 potential.
    Flop,
    /// The energy method with the LQR catch (eq 98), its own 0.01 s lag.
    Energy,
    /// The NMPC baseline with FLOP's cost (slow: about 1 ms a step).
    Nmpc,
}

impl Controller {
    /// The law of the cart-pole's runs.
    pub fn law(self) -> Law {
        match self {
            Controller::Flop => Law::Flop,
            Controller::Energy => Law::Energy,
            Controller::Nmpc => Law::Nmpc,
        }
    }

    /// Its name in tables.
    pub fn label(self) -> &'static str {
        match self {
            Controller::Flop => "FLOP (eq 97)",
            Controller::Energy => "energy + LQR (eq 98)",
            Controller::Nmpc => "NMPC",
        }
    }
}

/// A cart-pole scenario: the run's settings, every one a key of its file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CartPoleScenario {
    /// Who flies `run` and `sweep`: `"flop"`, `"energy"` or `"nmpc"`.
    pub controller: Controller,
    /// The initial state [x, θ, ẋ, θ̇] (m, rad, m/s, rad/s).
    pub initial_state: Vec<f64>,
    /// The target state.
    pub target: Vec<f64>,
    /// The run's length (s).
    pub horizon: f64,
    /// The integrator's step (s).
    pub step: f64,
    /// The control period (s), a whole multiple of the step.
    pub control_period: f64,
    /// The lower force limit (N).
    pub u_min: f64,
    /// The upper force limit (N).
    pub u_max: f64,
    /// Q's diagonal.
    pub q: Vec<f64>,
    /// R.
    pub r: f64,
    /// S's diagonal, the weight on the state's rates (eq 97).
    pub s: Vec<f64>,
    /// Δτ (s).
    pub dtau: f64,
    /// FLOP's actuator time constant τ (s; the energy method keeps its own 0.01 s).
    pub actuator_lag: f64,
    /// The sensor noise's standard deviation per state (0 for none).
    pub noise_std: Vec<f64>,
    /// The noise generator's seed.
    pub seed: u64,
    /// The pendulum: `"point_mass"` (eq 90) or `"rod"` (a uniform rod).
    #[serde(with = "pendulum_name")]
    pub pendulum: Pendulum,
    /// The true plant against the controller's model (case 3).
    pub truth_scale: TruthScale,
    /// When an impulse jolts θ̇ (s; case 4).
    pub impulse_time: f64,
    /// The jump of θ̇ it causes (rad/s; 0 for none).
    pub impulse_rate: f64,
    /// The controller's plant's parameters by name: masses, length, gravity, and eq
    /// 95's heights k and widths α.
    pub params: BTreeMap<String, f64>,
}

/// A pendulum as a scenario file names it.
mod pendulum_name {
    use crate::cartpole::Pendulum;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(p: &Pendulum, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(p.name())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Pendulum, D::Error> {
        let name = String::deserialize(d)?;
        Pendulum::named(&name).ok_or_else(|| {
            let names: Vec<&str> = Pendulum::ALL.iter().map(|(n, _)| *n).collect();
            serde::de::Error::custom(format!(
                "unknown pendulum `{name}`; the pendulums are: {}",
                names.join(", ")
            ))
        })
    }
}

/// The parameters that must be > 0: the masses, the length, gravity and the widths of
/// eq 95's Gaussians (the heights k may take any sign).
pub const POSITIVE_PARAMS: [&str; 7] = ["m_cart", "m_pole", "l", "g", "a1", "a2", "a3"];

const PLANTS: [flop_studies::PlantInfo; 2] = [
    flop_studies::plant_info!(CartPole, include_str!("../cartpole.rs")),
    flop_studies::plant_info!(CartPoleRod, include_str!("../cartpole.rs")),
];

const SCENARIOS: [ScenarioInfo; 4] = [
    ScenarioInfo {
        name: "hanging",
        about: "case 1: from rest hanging, θ0 = π",
    },
    ScenarioInfo {
        name: "horizontal",
        about: "case 2: from rest at θ0 = π/2",
    },
    ScenarioInfo {
        name: "perturbed",
        about: "case 3: case 1 with the true masses and length off by ±10 % (seeded)",
    },
    ScenarioInfo {
        name: "impulse",
        about: "case 4: case 1 with an impulse on θ̇ at t = 15 s",
    },
];

const ABOUT: About = About {
    name: "cartpole",
    title: "the cart-pole swing-up",
    section: "§2.8",
    plants: &PLANTS,
    scenarios: &SCENARIOS,
};

const LIMITS: [Limit; 17] = [
    timing::TIMING_LIMITS[0],
    timing::TIMING_LIMITS[1],
    timing::TIMING_LIMITS[2],
    timing::TIMING_LIMITS[3],
    Limit::within("initial_state", -1e6, 1e6, "the initial state"),
    Limit::within("target", -1e6, 1e6, "the target"),
    Limit::within("u_min", -1e6, 1e6, "N, the lower force limit"),
    Limit::within("u_max", -1e6, 1e6, "N, the upper force limit"),
    Limit::within("q", 0.0, 1e12, "Q's diagonal"),
    Limit::above("r", 0.0, 1e12, "R, positive definite"),
    Limit::within("s", 0.0, 1e12, "S's diagonal"),
    Limit::within(
        "actuator_lag",
        0.0,
        100.0,
        "s, the actuator's time constant",
    ),
    Limit::within("noise_std", 0.0, 1e6, "the noise's standard deviations"),
    Limit::above("truth_scale", 0.0, 100.0, "the true plant's factors"),
    Limit::within("impulse_time", 0.0, 86_400.0, "s, the impulse's time"),
    Limit::within("impulse_rate", -1e3, 1e3, "rad/s, the impulse's jump of θ̇"),
    Limit::within("params", -1e12, 1e12, "the plant's parameters"),
];

const METRICS: [Metric; 9] = flop_studies::with_smoothness![
    Metric {
        key: "time_to_upright_s",
        label: "time to upright",
        unit: "s",
        decimals: 2,
        worse: Worse::Higher,
    },
    Metric {
        key: "max_travel_m",
        label: "max |x|",
        unit: "m",
        decimals: 3,
        worse: Worse::Higher,
    },
    Metric {
        key: "max_accel_g",
        label: "max |ẍ|",
        unit: "g",
        decimals: 3,
        worse: Worse::Higher,
    },
    Metric {
        key: "J",
        label: "J(T)",
        unit: "",
        decimals: 1,
        worse: Worse::Higher,
    },
];

/// The built-in settings of a thesis case.
pub fn defaults(case: Case) -> CartPoleScenario {
    let run = Run::case(Law::Flop, case);
    let cost = run.cost;
    let scale = |truth: f64, model: f64| truth / model;
    let (impulse_time, impulse_rate) = match case {
        Case::Impulse => (cartpole::IMPULSE_TIME, cartpole::IMPULSE_RATE),
        _ => (cartpole::IMPULSE_TIME, 0.0),
    };
    CartPoleScenario {
        controller: Controller::Flop,
        initial_state: run.x0.iter().copied().collect(),
        target: cost.target.iter().copied().collect(),
        horizon: run.config.horizon,
        step: run.config.step,
        control_period: run.config.control_period,
        u_min: run.config.u_min[0],
        u_max: run.config.u_max[0],
        q: cost.q.diagonal().iter().copied().collect(),
        r: cost.r[(0, 0)],
        s: cost.s.diagonal().iter().copied().collect(),
        dtau: cost.dtau,
        actuator_lag: run.lag,
        noise_std: vec![0.0; 4],
        seed: 0,
        pendulum: run.pendulum,
        truth_scale: TruthScale {
            m_cart: scale(run.truth.m_cart, run.model.m_cart),
            m_pole: scale(run.truth.m_pole, run.model.m_pole),
            l: scale(run.truth.l, run.model.l),
        },
        impulse_time,
        impulse_rate,
        params: timing::params_of(&CartPole::new(run.model)),
    }
}

/// The case a scenario name stands for.
fn case_named(name: &str) -> Option<Case> {
    match name {
        "hanging" => Some(Case::Hanging),
        "horizontal" => Some(Case::Horizontal),
        "perturbed" => Some(Case::Perturbed(1)),
        "impulse" => Some(Case::Impulse),
        _ => None,
    }
}

/// The run of the scenario under `law`: the controller's plant from `params` and
/// `pendulum`, the truth scaled by `truth_scale`, Q's and S's diagonals, R, Δτ, FLOP's
/// actuator lag (the energy method keeps its [`cartpole::ENERGY_LAG`]).
pub fn run_of(s: &CartPoleScenario, law: Law) -> Run {
    let mut model = CartPoleParams::default();
    timing::apply_params::<CartPole>(&s.params, &mut model);
    let mut run = Run::from_angle_on(law, s.initial_state[1], model, s.pendulum);
    run.truth = CartPoleParams {
        m_cart: model.m_cart * s.truth_scale.m_cart,
        m_pole: model.m_pole * s.truth_scale.m_pole,
        l: model.l * s.truth_scale.l,
        ..model
    };
    if law != Law::Energy {
        run.lag = s.actuator_lag;
    }
    if s.impulse_rate != 0.0 {
        run.disturbances = vec![Disturbance {
            state: S.omega,
            kind: DisturbanceKind::Impulse {
                time: s.impulse_time,
                magnitude: s.impulse_rate,
            },
        }];
    }
    let diag =
        |v: &[f64]| SMatrix::from_diagonal(&SVector::<f64, 4>::from_iterator(v.iter().copied()));
    run.x0 = SVector::from_iterator(s.initial_state.iter().copied());
    run.cost.target = SVector::from_iterator(s.target.iter().copied());
    run.cost.q = diag(&s.q);
    run.cost.s = diag(&s.s);
    run.cost.r = SMatrix::from([[s.r]]);
    run.cost.dtau = s.dtau;
    run.config.horizon = s.horizon;
    run.config.step = s.step;
    run.config.control_period = s.control_period;
    run.config.u_min = SVector::from([s.u_min]);
    run.config.u_max = SVector::from([s.u_max]);
    run.noise = s.noise_std.iter().any(|&v| v > 0.0).then(|| SensorNoise {
        std_dev: SVector::from_iterator(s.noise_std.iter().copied()),
        seed: s.seed,
    });
    run
}

fn time_text(t: Option<f64>) -> String {
    t.map_or("never".to_string(), |t| format!("{t:.2}"))
}

/// The header of the figures table.
pub fn table_header() -> String {
    format!(
        "{:<28} {:>12} {:>9} {:>12} {:>12} {:>10} {:>7}",
        "run", "upright [s]", "up at T", "max |x| [m]", "max |ẍ| [g]", "J(T)", "peak |u|"
    )
}

/// One row of the figures table.
pub fn table_row(name: &str, f: &Figures, traj: &Trajectory<4, 1>) -> String {
    format!(
        "{name:<28} {:>12} {:>9} {:>12} {:>12} {:>10} {:>7}",
        time_text(f.time_to_upright),
        if f.up_at_end { "yes" } else { "no" },
        fixed(f.max_travel, 3),
        fixed(f.max_accel_g, 3),
        fixed(f.cost, 1),
        fixed(traj.peak_input()[0], 2)
    )
}

/// Stages θ (modulo a turn, in degrees), x and u against time of `runs` as
/// `{prefix}theta.svg`, `{prefix}x.svg` and `{prefix}u.svg`.
pub fn stage_plots(
    out: &mut Output,
    prefix: &str,
    title: &str,
    runs: &[(&str, &Trajectory<4, 1>)],
) -> Result<(), StudyError> {
    type Pick = fn(&SVector<f64, 4>, &SVector<f64, 1>) -> f64;
    let axes: [(&str, &str, Pick); 3] = [
        ("theta", "θ [deg], 0 upright", |x, _| {
            cartpole::wrap_angle(x[S.theta]).to_degrees()
        }),
        ("x", "cart position x [m]", |x, _| x[S.x]),
        ("u", "applied force u [N]", |_, u| u[0]),
    ];
    for (name, label, pick) in axes {
        let series: Vec<Series> = runs
            .iter()
            .map(|(run, t)| Series {
                label: run,
                points: t
                    .t
                    .iter()
                    .zip(t.x.iter().zip(&t.u))
                    .map(|(&time, (x, u))| (time, pick(x, u)))
                    .collect(),
            })
            .collect();
        out.chart(
            &format!("{prefix}{name}.svg"),
            (title, "t [s]", label),
            &series,
        )?;
    }
    Ok(())
}

impl Study for CartPoleStudy {
    type Scenario = CartPoleScenario;

    fn about(&self) -> &About {
        &ABOUT
    }

    fn scenario(&self, name: &str) -> Option<CartPoleScenario> {
        case_named(name).map(defaults)
    }

    fn quick(&self, _: &Self::Scenario) -> &'static str {
        "horizon = 0.5\n"
    }

    fn limits(&self) -> &[Limit] {
        &LIMITS
    }

    fn check(&self, s: &CartPoleScenario) -> Result<(), Setting> {
        for (key, v) in [
            ("initial_state", &s.initial_state),
            ("target", &s.target),
            ("q", &s.q),
            ("s", &s.s),
            ("noise_std", &s.noise_std),
        ] {
            timing::check_len(key, v, 4)?;
        }
        timing::check_timing(s.horizon, s.step, s.control_period)?;
        timing::check_input_limits(&[s.u_min], &[s.u_max])?;
        timing::check_positive_params(&s.params, &POSITIVE_PARAMS)
    }

    fn run(&self, s: &CartPoleScenario, out: &mut Output) -> Result<(), StudyError> {
        let run = run_of(s, s.controller.law());
        let (traj, f) = run.figures().map_err(StudyError::run)?;
        out.trajectory::<CartPole, 4, 1>("run.csv", &traj)?;
        stage_plots(
            out,
            "run_",
            &format!("cart-pole swing-up under {}", s.controller.label()),
            &[(s.controller.label(), &traj)],
        )?;
        say!(
            "cartpole (thesis §2.8): x0 = {:?}, dtau = {}, |u| ≤ {} N, τ = {} s, {} s; {}, M = {} kg, m = {} kg, l = {} m",
            s.initial_state,
            shortest(s.dtau),
            shortest(s.u_max),
            shortest(run.actuator_lag()),
            shortest(s.horizon),
            run.pendulum.name(),
            shortest(run.model.m_cart),
            shortest(run.model.m_pole),
            shortest(run.model.l)
        );
        say!("{}", table_header());
        say!("{}", table_row(s.controller.label(), &f, &traj));
        Ok(())
    }

    fn baseline(&self, _: &CartPoleScenario) -> Result<&'static str, String> {
        Ok("the energy method with an LQR catch (eq 98)")
    }

    fn compare(&self, s: &CartPoleScenario, out: &mut Output) -> Result<(), StudyError> {
        let flop = run_of(s, Law::Flop);
        let energy = run_of(s, Law::Energy);
        let (tf, ff) = flop.figures().map_err(StudyError::run)?;
        let (te, fe) = energy.figures().map_err(StudyError::run)?;
        out.trajectory::<CartPole, 4, 1>("compare_flop.csv", &tf)?;
        out.trajectory::<CartPole, 4, 1>("compare_energy.csv", &te)?;
        stage_plots(
            out,
            "compare_",
            "cart-pole: FLOP against the energy method",
            &[("FLOP", &tf), ("energy + LQR", &te)],
        )?;
        say!(
            "cartpole (thesis §2.8): FLOP (τ = {} s) against energy + LQR catch (τ = {} s), x0 = {:?}, |u| ≤ {} N",
            flop.actuator_lag(),
            energy.actuator_lag(),
            s.initial_state,
            shortest(s.u_max)
        );
        say!("{}", table_header());
        say!("{}", table_row("FLOP (eq 97)", &ff, &tf));
        say!("{}", table_row("energy + LQR (eq 98)", &fe, &te));
        Ok(())
    }

    fn campaign(&self, _: &CartPoleScenario) -> Result<CampaignPlan, String> {
        let [(x_lo, x_hi), (t_lo, t_hi), (v_lo, v_hi), (w_lo, w_hi)] = CAMPAIGN_RANGES;
        Ok(CampaignPlan {
            draws: format!(
                "x0 ∈ [{x_lo}, {x_hi}] m, θ0 ∈ [{t_lo:.3}, {t_hi:.3}] rad, ẋ0 ∈ [{v_lo}, {v_hi}] m/s, θ̇0 ∈ [{w_lo}, {w_hi}] rad/s, the true masses and length ±10 %, uniformly"
            ),
            success: "upright (|θ| < 5°, |θ̇| < 0.5 rad/s) over the last 2 s".into(),
            metrics: &METRICS,
            rank_by: 1,
            // Δτ and the potential are the thesis's and were chosen on case 1, not on
            // campaign runs; the 99.8 % of `docs/models/cartpole.md` was first
            // measured on seed 0.
            tuning_seeds: Some(TuningSeeds {
                base: 0,
                runs: 1000,
            }),
            default_runs: 1000,
        })
    }

    fn draw(&self, s: &CartPoleScenario, run: RunSeed) -> CartPoleScenario {
        // The stream of the study's own campaigns (`cartpole::campaign_run`): seeded by
        // the campaign's seed, one stream per run.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(run.base);
        rng.set_stream(run.index);
        let initial_state = (0..4)
            .map(|i| {
                let (lo, hi) = CAMPAIGN_RANGES[i];
                rng.gen_range(lo..=hi)
            })
            .collect();
        let mut factor = || rng.gen_range(0.9..=1.1);
        CartPoleScenario {
            initial_state,
            truth_scale: TruthScale {
                m_cart: factor(),
                m_pole: factor(),
                l: factor(),
            },
            ..s.clone()
        }
    }

    fn outcome(&self, s: &CartPoleScenario) -> Result<Outcome, StudyError> {
        let (traj, f) = run_of(s, s.controller.law())
            .figures()
            .map_err(StudyError::run)?;
        Ok(Outcome {
            success: f.up_at_end,
            verdict: if f.up_at_end { "up" } else { "not up" },
            values: flop_studies::smoothness::appended(
                vec![
                    f.time_to_upright,
                    Some(f.max_travel),
                    Some(f.max_accel_g),
                    Some(f.cost),
                ],
                &traj,
            ),
        })
    }

    fn tuning(&self, _: &CartPoleScenario) -> Result<TunePlan, String> {
        Ok(TunePlan {
            knobs: vec![Knob {
                key: "dtau",
                min: 1e-3,
                max: 1e2,
                log: true,
            }],
            score: "J(T) of the run (it weighs the cart's travel through Q₁₁), among runs that end upright".into(),
        })
    }

    fn score(&self, s: &CartPoleScenario) -> Result<Option<f64>, StudyError> {
        let (_, f) = run_of(s, Law::Flop).figures().map_err(StudyError::run)?;
        Ok(f.up_at_end.then_some(f.cost))
    }
}
