//! A study of a plant of our own with every verb of `flop`: two tanks in cascade, the
//! lower one's level held by a pump into the upper one, without overflowing the upper
//! one.
//!
//! The plant is written once with `plant!`; the study is one implementation of
//! [`flop_studies::Study`] (its scenarios, checks, run, comparison with a PI baseline,
//! campaign and tuning); `main` is one call into `flop_studies`. What that gives:
//!
//! ```sh
//! cargo run -p own-study -- list
//! cargo run -p own-study -- run tanks --scenario empty
//! cargo run -p own-study -- run tanks --print-config > my.toml
//! cargo run -p own-study -- compare tanks
//! cargo run -p own-study -- sweep tanks --runs 200 --seed 1
//! cargo run -p own-study -- sweep tanks --runs 200 --seed 1 --shard 0/2   # … and 1/2
//! cargo run -p own-study -- merge tanks out/tanks/level/sweep_shard_*.csv
//! cargo run -p own-study -- tune tanks
//! cargo run -p own-study -- expand tanks
//! ```

use flop_runtime::{
    plant, simulate_with, Controller, FlopController, FlopError, Perturbations, Plant, SVector,
    SimConfig, Trajectory,
};
use flop_studies::output::fixed;
use flop_studies::{
    About, AnyStudy, CampaignPlan, Knob, Limit, Metric, Outcome, Output, RunSeed, ScenarioInfo,
    Series, Setting, Study, StudyError, TunePlan, Worse,
};
use rand::Rng;
use serde::{Deserialize, Serialize};

plant! {
    /// Two tanks in cascade (Torricelli's law): a pump fills the upper tank, which
    /// drains through an orifice into the lower one, which drains to a sump. Levels in
    /// metres, the pump's flow in litres a second.
    pub Tanks {
        params {
            area: 0.02,      // each tank's cross-section, m²
            outlet1: 5e-5,   // the upper tank's orifice, m²
            outlet2: 5e-5,   // the lower tank's, m²
            g: 9.81,
            rim: 1.0,        // the upper tank's rim, m
        }
        state { h1, h2 }
        input { pump }
        dynamics {
            let drain1 = outlet1 * (2.0 * g * h1).sqrt();
            der(h1) = (pump / 1000.0 - drain1) / area;
            der(h2) = (drain1 - outlet2 * (2.0 * g * h2).sqrt()) / area;
        }
        cost {
            target { h1: 0.5, h2: 0.5 }
            Q = diag(1.0, 1.0e4);
            R = diag(1.0);
            // A wall 2 cm below the rim: what keeps the upper tank from overflowing
            // while the pump fills the lower one as fast as it can. Steep, so that
            // its slope at the target (e^-36 of its height) shifts nothing.
            penalty = 1.0e3 * (200.0 * (h1 - rim + 0.02)).exp();
            dtau = 5.0;
        }
    }
}

/// Who holds the level.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
enum Pilot {
    /// FLOP with the overflow wall.
    Flop,
    /// Cascade control, as process plants hold a level fed through another tank: an
    /// outer PI loop on the lower level sets the upper level's reference (kept 5 cm
    /// below the rim), an inner P loop on the upper level sets the pump, the
    /// equilibrium flow fed forward; the integral stops while a reference or the pump
    /// is at a limit.
    Pi,
}

/// A scenario of the tanks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct TanksScenario {
    /// Who holds the level in `run` and `sweep`.
    pilot: Pilot,
    /// The levels at the start (m).
    initial: [f64; 2],
    /// The lower tank's level to hold (m).
    target: f64,
    /// The run's length (s).
    horizon: f64,
    /// The pump's largest flow (L/s; it cannot pump back).
    pump_max: f64,
    /// FLOP's Δτ (s).
    dtau: f64,
    /// The cascade's gains: the outer PI's (m of upper reference per m of lower error,
    /// and per m s of its integral) and the inner P's (L/s per m of upper error). The
    /// defaults, 4, 0.01 and 3, are the best of a hand scan of 0.5-4, 0.003-0.03 and
    /// 1-10 on the two scenarios.
    pi_gains: [f64; 3],
    /// The true orifices against the controller's model (factors).
    truth: [f64; 2],
}

/// The step and the control period (s).
const STEP: f64 = 0.05;
const PERIOD: f64 = 0.5;
/// Settled: the lower level within 1 cm of its target...
const BAND: f64 = 0.01;
/// ... for the last minute of the run.
const HOLD: f64 = 60.0;

const PLANTS: [flop_studies::PlantInfo; 1] =
    [flop_studies::plant_info!(Tanks, include_str!("main.rs"))];

const SCENARIOS: [ScenarioInfo; 2] = [
    ScenarioInfo {
        name: "level",
        about: "from 20 cm and 10 cm, hold the lower tank at 50 cm",
    },
    ScenarioInfo {
        name: "empty",
        about:
            "from empty tanks (1 mm), fill the lower one to 80 cm without overflowing the upper one",
    },
];

const ABOUT: About = About {
    name: "tanks",
    title: "two tanks in cascade",
    section: "an example",
    plants: &PLANTS,
    scenarios: &SCENARIOS,
};

const LIMITS: [Limit; 7] = [
    Limit::above("initial", 0.0, 1.0, "m, each level (the rim is at 1 m)"),
    Limit::above("target", 0.0, 0.95, "m"),
    Limit::above("horizon", 0.0, 86_400.0, "s"),
    Limit::above("pump_max", 0.0, 10.0, "L/s"),
    Limit::within("dtau", 1e-3, 1e4, "s"),
    Limit::within("pi_gains", 0.0, 1e3, "the PI gains"),
    Limit::within("truth", 0.5, 1.5, "the true orifices' factors"),
];

// The study's own figures, then how smooth the pump's command was (the same five for
// every study, `flop_studies::smoothness`).
const METRICS: [Metric; 8] = flop_studies::with_smoothness![
    Metric {
        key: "settling_s",
        label: "settled for good",
        unit: "s",
        decimals: 1,
        worse: Worse::Higher,
    },
    Metric {
        key: "overshoot_cm",
        label: "lower tank's overshoot",
        unit: "cm",
        decimals: 2,
        worse: Worse::Higher,
    },
    Metric {
        key: "peak_upper_m",
        label: "upper tank's highest level",
        unit: "m",
        decimals: 3,
        worse: Worse::Higher,
    },
];

/// The cascade baseline ([`Pilot::Pi`]).
struct Cascade {
    gains: [f64; 3],
    target: f64,
    /// The upper level and the flow at the target (the model's).
    upper: f64,
    feed: f64,
    max: f64,
    integral: f64,
}

/// How far below the rim the cascade keeps the upper level's reference (m).
const CASCADE_MARGIN: f64 = 0.05;

impl Controller<2, 1> for Cascade {
    type Error = FlopError;

    fn control(&mut self, _: f64, x: &SVector<f64, 2>) -> Result<SVector<f64, 1>, FlopError> {
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(FlopError::NonFiniteState { index, value });
        }
        let [kp, ki, inner] = self.gains;
        let e = self.target - x[1];
        let raw_ref = self.upper + kp * e + ki * self.integral;
        let reference = raw_ref.clamp(0.0, 1.0 - CASCADE_MARGIN);
        let raw = self.feed + inner * (reference - x[0]);
        let u = raw.clamp(0.0, self.max);
        // Anti-windup: integrate only while neither the reference nor the pump is held
        // at a limit.
        if u == raw && reference == raw_ref {
            self.integral += e * PERIOD;
        }
        Ok(SVector::from([u]))
    }
}

struct TanksStudy;

impl TanksStudy {
    /// The run of `s` under `pilot`.
    fn fly(&self, s: &TanksScenario, pilot: Pilot) -> Result<Trajectory<2, 1>, StudyError> {
        let model = Tanks::default();
        let mut truth = model;
        truth.params.outlet1 *= s.truth[0];
        truth.params.outlet2 *= s.truth[1];
        let mut cost = Tanks::default_cost();
        // The upper tank's level that feeds the target through the model's orifices.
        let p = &model.params;
        let h1 = s.target * (p.outlet2 / p.outlet1).powi(2);
        cost.target = SVector::from([h1, s.target]);
        cost.dtau = s.dtau;
        let mut config = SimConfig::new(s.horizon, STEP);
        config.control_period = PERIOD;
        config.u_min = SVector::from([0.0]);
        config.u_max = SVector::from([s.pump_max]);
        let x0 = SVector::from(s.initial);
        let extras = Perturbations::default();
        let mut flop = FlopController::new(model, cost).map_err(StudyError::run)?;
        flop.set_input_limits(config.u_min, config.u_max)
            .map_err(StudyError::run)?;
        let u_t = *flop.target_input();
        let traj = match pilot {
            Pilot::Flop => simulate_with(&truth, &mut flop, x0, &cost, &u_t, &config, &extras),
            Pilot::Pi => {
                let mut cascade = Cascade {
                    gains: s.pi_gains,
                    target: s.target,
                    upper: h1,
                    feed: u_t[0],
                    max: s.pump_max,
                    integral: 0.0,
                };
                simulate_with(&truth, &mut cascade, x0, &cost, &u_t, &config, &extras)
            }
        };
        traj.map_err(|f| StudyError::run(f.error))
    }

    /// Settled for good (s), the overshoot (cm) and the upper tank's peak (m).
    fn figures(s: &TanksScenario, traj: &Trajectory<2, 1>) -> (Option<f64>, f64, f64) {
        // The first time from which the lower level stays within the band.
        let settle = traj
            .x
            .iter()
            .zip(&traj.t)
            .rev()
            .take_while(|(x, _)| (x[1] - s.target).abs() <= BAND)
            .last()
            .map(|(_, t)| *t);
        let rising = s.initial[1] < s.target;
        let overshoot = traj
            .x
            .iter()
            .map(|x| {
                if rising {
                    x[1] - s.target
                } else {
                    s.target - x[1]
                }
            })
            .fold(0.0, f64::max);
        let peak = traj
            .x
            .iter()
            .map(|x| x[0])
            .fold(f64::NEG_INFINITY, f64::max);
        (settle, 100.0 * overshoot, peak)
    }

    fn report(label: &str, s: &TanksScenario, traj: &Trajectory<2, 1>) {
        let (settle, overshoot, peak) = Self::figures(s, traj);
        flop_studies::say!(
            "{label:<5} settled within 1 cm {}; overshoot {} cm; the upper tank's highest level {} m (rim 1 m)",
            settle.map_or("never".into(), |t| format!("from {} s", fixed(t, 1))),
            fixed(overshoot, 2),
            fixed(peak, 3)
        );
    }

    fn plot(
        out: &mut Output,
        prefix: &str,
        runs: &[(&str, &Trajectory<2, 1>)],
    ) -> Result<(), StudyError> {
        for (name, what, pick) in [("levels", "level [m]", 2usize), ("pump", "pump [L/s]", 3)] {
            let mut series = Vec::new();
            for (label, t) in runs {
                let columns: &[usize] = if pick == 2 { &[0, 1] } else { &[2] };
                for &c in columns {
                    let points =
                        t.t.iter()
                            .zip(t.x.iter().zip(&t.u))
                            .map(|(&time, (x, u))| (time, if c == 2 { u[0] } else { x[c] }))
                            .collect();
                    series.push(Series {
                        label: match (c, *label) {
                            (0, "FLOP") => "FLOP: upper",
                            (1, "FLOP") => "FLOP: lower",
                            (0, _) => "PI: upper",
                            (1, _) => "PI: lower",
                            (_, "FLOP") => "FLOP",
                            _ => "PI",
                        },
                        points,
                    });
                }
            }
            out.chart(
                &format!("{prefix}_{name}.svg"),
                (&format!("two tanks: {name}"), "t [s]", what),
                &series,
            )?;
        }
        Ok(())
    }
}

impl Study for TanksStudy {
    type Scenario = TanksScenario;

    fn about(&self) -> &About {
        &ABOUT
    }

    fn scenario(&self, name: &str) -> Option<TanksScenario> {
        let base = TanksScenario {
            pilot: Pilot::Flop,
            initial: [0.2, 0.1],
            target: 0.5,
            horizon: 600.0,
            pump_max: 0.5,
            dtau: 5.0,
            pi_gains: [4.0, 0.01, 3.0],
            truth: [1.0, 1.0],
        };
        match name {
            "level" => Some(base),
            "empty" => Some(TanksScenario {
                initial: [0.001, 0.001],
                target: 0.8,
                ..base
            }),
            _ => None,
        }
    }

    fn quick(&self, _: &TanksScenario) -> &'static str {
        "horizon = 20.0\n"
    }

    fn limits(&self) -> &[Limit] {
        &LIMITS
    }

    fn check(&self, s: &TanksScenario) -> Result<(), Setting> {
        if s.horizon < PERIOD {
            return Err(Setting::new(
                "horizon",
                format!("must be at least the control period, {PERIOD} s"),
            ));
        }
        Ok(())
    }

    fn run(&self, s: &TanksScenario, out: &mut Output) -> Result<(), StudyError> {
        let traj = self.fly(s, s.pilot)?;
        let label = match s.pilot {
            Pilot::Flop => "FLOP",
            Pilot::Pi => "PI",
        };
        Self::report(label, s, &traj);
        out.trajectory::<Tanks, 2, 1>("run.csv", &traj)?;
        Self::plot(out, "run", &[(label, &traj)])
    }

    fn baseline(&self, _: &TanksScenario) -> Result<&'static str, String> {
        Ok("cascade control: a PI loop on the lower level setting the upper level, a P loop on the upper level setting the pump")
    }

    fn compare(&self, s: &TanksScenario, out: &mut Output) -> Result<(), StudyError> {
        let flop = self.fly(s, Pilot::Flop)?;
        let pi = self.fly(s, Pilot::Pi)?;
        Self::report("FLOP", s, &flop);
        Self::report("PI", s, &pi);
        out.trajectory::<Tanks, 2, 1>("compare_flop.csv", &flop)?;
        out.trajectory::<Tanks, 2, 1>("compare_pi.csv", &pi)?;
        Self::plot(out, "compare", &[("FLOP", &flop), ("PI", &pi)])
    }

    fn campaign(&self, _: &TanksScenario) -> Result<CampaignPlan, String> {
        Ok(CampaignPlan {
            draws: "both levels 5-95 cm at the start; the true orifices ±10 % of the model's".into(),
            success: "the lower level within 1 cm of its target for the last minute, the upper tank never over its rim".into(),
            metrics: &METRICS,
            rank_by: 0,
            tuning_seeds: None,
            default_runs: 200,
        })
    }

    fn draw(&self, s: &TanksScenario, run: RunSeed) -> TanksScenario {
        let mut rng = run.rng();
        TanksScenario {
            initial: [rng.gen_range(0.05..=0.95), rng.gen_range(0.05..=0.95)],
            truth: [rng.gen_range(0.9..=1.1), rng.gen_range(0.9..=1.1)],
            ..s.clone()
        }
    }

    fn outcome(&self, s: &TanksScenario) -> Result<Outcome, StudyError> {
        let traj = self.fly(s, s.pilot)?;
        let (settle, overshoot, peak) = Self::figures(s, &traj);
        let held = settle.is_some_and(|t| t <= s.horizon - HOLD);
        let (success, verdict) = match (peak >= 1.0, held) {
            (true, _) => (false, "overflowed"),
            (false, true) => (true, "held"),
            (false, false) => (false, "not settled"),
        };
        Ok(Outcome {
            success,
            verdict,
            values: flop_studies::smoothness::appended(
                vec![settle, Some(overshoot), Some(peak)],
                &traj,
            ),
        })
    }

    fn tuning(&self, s: &TanksScenario) -> Result<TunePlan, String> {
        if s.pilot != Pilot::Flop {
            return Err("tunes FLOP's Δτ; this scenario's pilot is the PI loop".into());
        }
        Ok(TunePlan {
            knobs: vec![Knob {
                key: "dtau",
                min: 0.05,
                max: 500.0,
                log: true,
            }],
            score: "the time to settle for good, among runs that do not overflow".into(),
        })
    }

    fn score(&self, s: &TanksScenario) -> Result<Option<f64>, StudyError> {
        let o = self.outcome(s)?;
        Ok(if o.verdict == "overflowed" {
            None
        } else {
            o.values[0]
        })
    }
}

fn main() -> std::process::ExitCode {
    let studies: [&dyn AnyStudy; 1] = [&TanksStudy];
    flop_studies::main("own-study", &studies)
}
