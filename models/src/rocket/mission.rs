//! The whole descent of thesis §5.3-5.4 (eq 134, Figs 61-66) as one flight of five
//! phases switched on the state by a [`Schedule`]:
//!
//! 1. **flip**: at 100 km and 10,000 km/h the stage turns from 45° of pitch to 180°,
//!    its engines forward, on its cold-gas thrusters (the attitude and the rates
//!    weighted: Q_FLIP). It ends when the attitude is within [`FLIP_TOLERANCE`] of its
//!    target and the rates are below [`SETTLED_RATE`].
//! 2. **coast**: the engines stay forward, the attitude held against the velocity
//!    through the air, until the stage falls to the entry burn's altitude.
//! 3. **entry burn**: three engines brake the stage to the re-entry speed (the thesis's
//!    "reducing the effect of gravity using the main engines"; Q_reentry weights the
//!    attitude, the velocity against v_T and the rates). It ends when the speed falls to
//!    |v_T|, which the supervisor sets, aimed ([`Aiming::Predicted`]), when a prediction
//!    of the rest of the flight (`rocket/predictor.rs`) puts the stage's rest point on
//!    the pad.
//! 4. **descent**: engines off, the grid fins deployed, the attitude held against the
//!    velocity through the air and leaned so that the air's force carries the stage
//!    towards the pad. It ends when the stage falls at the speed of the landing burn's
//!    schedule at its height, which is when the engine must light.
//! 5. **landing**: the landing burn of [`super::landing`], one engine, to touchdown.
//!
//! The engines lit and the fins' deployment are the phases' own: the controller's model
//! takes them from the phase's parameters, the flown stage from the same table
//! ([`PHASE_ENGINES`], [`PHASE_FINS`]); the run is flown phase by phase, each from where
//! the last ended. The pad is at the origin and the stage starts `downrange` short of it.
//!
//! Where the thesis's numbers cannot all hold at once (its re-entry pitch of 80°, its
//! 30 km at 4,320 km/h), `docs/models/rocket.md` says what we fly instead.

use flop_runtime::supervised::Supervised;
use flop_runtime::{
    simulate_into, CostSpec, InputLinearisation, Phase, Plant, SVector, Schedule, Switch,
    Trajectory,
};

use super::landing::{
    self, config, flown, GuidanceLaw, Landing, LandingError, LandingTuning, Uncertainty,
    MIN_THROTTLE, STEP,
};
use super::steering::entry_velocity;
pub use super::targets::Aiming;
use super::targets::Targets;
use super::{pitched, M, N};
use super::{world_velocity, S};

pub use super::ignition::IGNITION_CEILING;
pub use super::measured::MissionResult;
use super::measured::Stretch;
use super::phases::{braked, flipped, ignition};
pub use super::phases::{
    COAST, DESCENT, ENTRY_BURN, FLIP, FLIP_TOLERANCE, LANDING, PHASES, PHASE_ENGINES, PHASE_FINS,
    SETTLED_RATE,
};
pub use super::steering::{CUT_OFF_FASTEST, CUT_OFF_SLOWEST};
use crate::checks::{above, non_negative, positive, within, BadSetting};
use crate::rigid_bodies::{rigid_body, Rocket, RocketParams};

/// How far short of the pad the nominal flight starts (m): where its calm flight came
/// down with the entry burn unaimed ([`Aiming::StopPoint`]) and the descent's earlier
/// guidance, as a drone ship is placed on the predicted impact point.
pub const NOMINAL_DOWNRANGE: f64 = 365.66e3;

/// The landing burn's velocity weight in the whole descent (the landing-burn study's
/// is 1e-2): at 1e-2 the attitude's demands drove the throttle (the gimbal's moment is
/// the thrust's), the stage braked below its schedule in the last seconds, stopped above
/// the pad on the throttle's 57 % floor and climbed away. Of the 200-descent campaign
/// (`campaign::descent_campaign`), 57 unaimed descents touched down faster than the
/// 3 m/s limit at 1e-2 and 3 at 1e-1; aimed ([`Aiming::Predicted`]), 35 and 1.
pub const LANDING_VELOCITY_WEIGHT: f64 = 1.0e-1;

/// The landing burn's approach speed in the whole descent (m/s,
/// `LandingTuning::approach_speed`; the landing-burn study keeps 10): the bound on the
/// offset's pull,
/// which with 10 m/s kept the law from closing on an aim point the prediction had moved
/// ahead (`burn_aim.rs`): of the 200-descent campaign, 150 land within the limits with
/// 10 m/s and 189 with 60 m/s (before the pull's reach bound in `guidance.rs`, 40 m/s
/// landed 11 fewer than 60 and 80 m/s one fewer).
pub const LANDING_APPROACH_SPEED: f64 = 60.0;

/// A descent from the flip to touchdown.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "studies", serde(deny_unknown_fields))]
pub struct Mission {
    /// The altitude at the flip (m).
    pub altitude: f64,
    /// The speed there, towards north (m/s).
    pub speed: f64,
    /// The flight path's angle above the horizon there (rad).
    pub climb: f64,
    /// The pitch there (rad): the body axis above the northern horizon.
    pub pitch: f64,
    /// How far short of the pad the stage starts, to the south (m).
    pub downrange: f64,
    /// The propellant aboard (kg).
    pub fuel: f64,
    /// The altitude at which the entry burn starts (m).
    pub entry_altitude: f64,
    /// The speed the entry burn brakes to (m/s).
    pub entry_speed: f64,
    /// The flight path's angle below the horizon it brakes to (rad).
    pub entry_angle: f64,
    /// The wind: the velocity the air moves with, north and east (m/s), at every height.
    pub wind: (f64, f64),
    /// The run's longest length (s).
    pub horizon: f64,
    /// How the stage differs from the controller's model of it.
    pub uncertainty: Uncertainty,
    /// The upper phases' settings.
    pub tuning: MissionTuning,
    /// The landing burn's settings.
    pub landing: LandingTuning,
}

/// The upper phases' penalties and the descent's guidance.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "studies", serde(deny_unknown_fields))]
pub struct MissionTuning {
    /// The attitude's weight K_q.
    pub attitude: f64,
    /// The rates' weight K_ω.
    pub rates: f64,
    /// The entry burn's velocity weight K_v.
    pub velocity: f64,
    /// Δτ (s).
    pub dtau: f64,
    /// The input weights R of the throttle, the gimbal's angles, the cold-gas pitch and
    /// yaw torques and the fins.
    pub input_weights: (f64, f64, f64, f64),
    /// The cold-gas roll torque's weight R, in every phase: the roll inertia is about a
    /// 34th of the pitch's at the flip (less as the propellant burns), and at the pitch's
    /// weight the roll loop's gain made the jets switch between their limits every 50 ms
    /// (a chatter a 0.2 m/s crosswind set off, whose 1°/s kept the flip from ever
    /// ending). The landing-burn study keeps its own weights (`LandingTuning`).
    pub roll_weight: f64,
    /// The descent's guidance time τ (s): it steers the predicted rest point R onto the
    /// pad as Ṙ = −R/τ (`steering::descent_guidance`).
    pub guidance_time: f64,
    /// The largest lean from the air's velocity the descent asks for (rad, 1-45°);
    /// the lean itself is the smallest that gives the acceleration asked for, or the one
    /// that gives the most (`lean.rs`: 4-6° in the nominal flight).
    pub max_lean: f64,
    /// How the entry burn aims at the pad.
    #[cfg_attr(feature = "studies", serde(default))]
    pub aiming: Aiming,
}

impl Default for MissionTuning {
    fn default() -> Self {
        MissionTuning {
            attitude: 1.0e3,
            rates: 1.0e3,
            velocity: 1.0e-4,
            dtau: 1.0,
            input_weights: (1.0, 1.0e2, 1.0e-10, 1.0e2),
            roll_weight: 1.0e-8,
            guidance_time: 3.0,
            max_lean: 12f64.to_radians(),
            aiming: Aiming::Predicted,
        }
    }
}

impl Mission {
    /// The thesis's flight: 100 km, 10,000 km/h level towards north, pitched 45°; the
    /// entry burn from 50 km to about 800 m/s, steered towards 60° below the horizon and
    /// cut off on its prediction ([`Aiming::Predicted`]; the thesis's descent starts at
    /// 1,200 m/s, from which the stage, with the pad 3 km further on, lands within the
    /// limits 27 m off (`docs/models/rocket.md`); 800 m/s is kept as a Falcon 9's entry burn
    /// brakes from about 1.4 km/s to 0.75 km/s between 62 and 36 km, webcast telemetry,
    /// and the pad's placement is this flight's); 40 t of
    /// propellant; the pad where the unaimed calm flight came down,
    /// [`NOMINAL_DOWNRANGE`]; the landing burn guided by the time-to-go law, leaning up
    /// to 25°, its velocity weighted [`LANDING_VELOCITY_WEIGHT`].
    pub fn nominal() -> Mission {
        Mission {
            altitude: 100.0e3,
            speed: 10_000.0 / 3.6,
            climb: 0.0,
            pitch: 45f64.to_radians(),
            downrange: NOMINAL_DOWNRANGE,
            fuel: 40.0e3,
            entry_altitude: 50.0e3,
            entry_speed: 800.0,
            entry_angle: 60f64.to_radians(),
            wind: (0.0, 0.0),
            horizon: 900.0,
            uncertainty: Uncertainty::default(),
            tuning: MissionTuning::default(),
            landing: LandingTuning {
                law: GuidanceLaw::TimeToGo,
                max_tilt: 25f64.to_radians(),
                velocity: LANDING_VELOCITY_WEIGHT,
                approach_speed: LANDING_APPROACH_SPEED,
                ..LandingTuning::default()
            },
        }
    }

    /// Checks the settings: finite; an altitude of 40-150 km over an entry altitude of
    /// 20 km or more; a speed of 0-4 km/s, a climb and a pitch within ±90° and ±180°; a
    /// re-entry speed of 300-2,000 m/s at 0-90° below the horizon; propellant of 0-60 t;
    /// a downrange distance within 2,000 km; a horizon of 0-1,800 s;
    /// the landing's checks on the rest; the tuning's weights ≥ 0, its Δτ, guidance time
    /// and lean > 0, the lean 1-45°.
    pub fn check(&self) -> Result<(), LandingError> {
        use std::f64::consts::{FRAC_PI_2, PI};
        within("altitude", self.altitude, 40.0e3, 150.0e3, " m")?;
        if !(self.entry_altitude.is_finite()
            && self.entry_altitude >= 20.0e3
            && self.entry_altitude < self.altitude)
        {
            return Err(BadSetting::new(
                "entry_altitude",
                format!(
                    "must be 20 km or more and below the altitude at the flip ({} m), found {} m",
                    self.altitude, self.entry_altitude
                ),
            )
            .into());
        }
        within("speed", self.speed, 0.0, 4000.0, " m/s")?;
        within("entry_speed", self.entry_speed, 300.0, 2000.0, " m/s")?;
        within("climb", self.climb, -FRAC_PI_2, FRAC_PI_2, " rad (±90°)")?;
        within("pitch", self.pitch, -PI, PI, " rad (±180°)")?;
        within(
            "entry_angle",
            self.entry_angle,
            0.0,
            FRAC_PI_2,
            " rad (0-90°)",
        )?;
        within("fuel", self.fuel, 0.0, 60.0e3, " kg")?;
        within("downrange", self.downrange, -2.0e6, 2.0e6, " m")?;
        above("horizon", self.horizon, 0.0, 1800.0, " s")?;
        // The landing's own checks on the wind, the uncertainty and its tuning, each
        // named by the mission's key.
        match self.burn().check() {
            Err(LandingError::Setting(e)) => {
                let e = match e.key.strip_prefix("tuning.") {
                    Some(rest) => BadSetting::new(format!("landing.{rest}"), e.message),
                    None => e,
                };
                return Err(e.into());
            }
            other => other?,
        }
        let t = &self.tuning;
        for (key, w) in [
            ("tuning.attitude", t.attitude),
            ("tuning.rates", t.rates),
            ("tuning.velocity", t.velocity),
        ] {
            non_negative(key, w)?;
        }
        let (ra, rb, rc, rd) = t.input_weights;
        for (key, v) in [
            ("tuning.dtau", t.dtau),
            ("tuning.input_weights[0]", ra),
            ("tuning.input_weights[1]", rb),
            ("tuning.input_weights[2]", rc),
            ("tuning.input_weights[3]", rd),
            ("tuning.roll_weight", t.roll_weight),
            ("tuning.guidance_time", t.guidance_time),
        ] {
            positive(key, v)?;
        }
        within(
            "tuning.max_lean",
            t.max_lean,
            1f64.to_radians(),
            45f64.to_radians(),
            " rad (1-45°: its table's step is 1°)",
        )?;
        Ok(())
    }

    /// The landing burn this mission ends with: its wind, uncertainty and tuning.
    fn burn(&self) -> Landing {
        let mut burn = Landing::nominal();
        burn.wind = self.wind;
        burn.uncertainty = self.uncertainty;
        burn.tuning = self.landing.clone();
        burn
    }

    /// The state at the flip.
    pub fn start(&self) -> SVector<f64, N> {
        let q = pitched(self.pitch);
        let mut x = SVector::<f64, N>::zeros();
        (x[S.north], x[S.down]) = (-self.downrange, -self.altitude);
        (x[S.q0], x[S.q1], x[S.q2], x[S.q3]) = (q[0], q[1], q[2], q[3]);
        let (s, c) = self.climb.sin_cos();
        let (u, v, w) =
            rigid_body::to_body(q[0], q[1], q[2], q[3], self.speed * c, 0.0, -self.speed * s);
        (x[S.u], x[S.v], x[S.w]) = (u, v, w);
        x[S.fuel] = self.fuel;
        x[S.throttle] = MIN_THROTTLE;
        x
    }
}

/// The parameters of phase `k`: the landing's plant with the phase's engines, fins and
/// penalties.
fn phase_params(mission: &Mission, k: usize) -> RocketParams {
    let mut p = landing::plant(&mission.burn()).params;
    (p.engines, p.fins) = (PHASE_ENGINES[k], PHASE_FINS[k]);
    let t = &mission.tuning;
    if k < LANDING {
        (p.w_att, p.w_rate, p.w_pos) = (t.attitude, t.rates, 0.0);
        // Only the entry burn weighs its velocity (against v_T, set as it flies).
        p.w_vel = if k == ENTRY_BURN { t.velocity } else { 0.0 };
        // The flip's attitude: pitched 180°, the engines forward.
        let q = pitched(std::f64::consts::PI);
        (p.qt0, p.qt1, p.qt2, p.qt3) = (q[0], q[1], q[2], q[3]);
        // The entry burn's v_T has no schedule; the descent keeps the landing's a_ref
        // and v_touch, which its switch reads (its velocity weight is 0).
        if k == ENTRY_BURN {
            p.a_ref = 0.0;
            // |v_T| is the re-entry speed from the start, so that the burn's end is read
            // right on entry; the supervisor gives v_T its direction.
            (p.vt_n, p.vt_e, p.vt_d) = (0.0, 0.0, mission.entry_speed);
        }
    }
    p
}

/// The phase's cost: Δτ and R (the weights are penalties in the parameters).
fn phase_cost(mission: &Mission, k: usize) -> CostSpec<N, M> {
    let mut cost = Rocket::default_cost();
    // The fins' and the roll's weights are the mission's in every phase (the landing
    // burn's tuning has none for the fins: its study flies with them stowed).
    let (dtau, (throttle, gimbal, torque, fin)) = if k < LANDING {
        (mission.tuning.dtau, mission.tuning.input_weights)
    } else {
        let (a, b, c) = mission.landing.input_weights;
        (
            mission.landing.dtau,
            (a, b, c, mission.tuning.input_weights.3),
        )
    };
    cost.dtau = dtau;
    let roll = mission.tuning.roll_weight;
    cost.r = flop_runtime::SMatrix::from_diagonal(&SVector::from([
        throttle, gimbal, gimbal, roll, torque, torque, fin, fin,
    ]));
    cost
}

/// Flies `mission` under FLOP, once [`Mission::check`] accepts it: the five phases in
/// order, to touchdown or the horizon.
pub fn fly(mission: &Mission) -> Result<MissionResult, LandingError> {
    mission.check()?;
    let burn = mission.burn();
    let model = landing::plant(&burn);
    let phase = |k: usize, until| {
        Phase::new(PHASES[k], phase_cost(mission, k))
            .with_params(phase_params(mission, k))
            .with_input(SVector::from([
                MIN_THROTTLE,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
            ]))
            .until(until)
    };
    let phases = [
        phase(FLIP, Switch::When(flipped)),
        // The coast ends at the entry altitude: the state `down` above −altitude.
        phase(
            COAST,
            Switch::StateAbove {
                state: S.down,
                value: -mission.entry_altitude,
            },
        ),
        phase(ENTRY_BURN, Switch::When(braked)),
        phase(DESCENT, Switch::When(ignition)),
        phase(LANDING, Switch::Never),
    ];
    let refused = LandingError::Controller;
    let mut schedule = Schedule::with_linearisation(model, phases, InputLinearisation::EveryStep)?;
    let sim = config(mission.horizon);
    schedule
        .controller_mut()
        .set_input_limits(sim.u_min, sim.u_max)
        .map_err(refused)?;
    // The entry burn's predictions fly the descent's model (its fins, its landing
    // schedule).
    let tuning = &mission.tuning;
    let mut targets = Targets::new(
        (tuning.guidance_time, tuning.max_lean),
        tuning.aiming,
        (mission.entry_speed, mission.entry_angle),
        mission.landing.clone(),
        phase_params(mission, 3),
    );
    let (aiming, entry_speed, entry_angle) = (
        mission.tuning.aiming,
        mission.entry_speed,
        mission.entry_angle,
    );
    let mut flop = Supervised::new(schedule, move |t, x: &SVector<f64, N>, s| {
        // Enter the phase this (t, x) is in first, so that its targets are set on its own
        // parameters before its first step (entering resets them to the phase's).
        s.advance(t, x)?;
        let k = s.current();
        let c = s.controller_mut();
        let p = *c.params();
        let Some((q, entry)) = targets.period(k, t, x, c.plant(), &p) else {
            return Ok(());
        };
        c.update_params(|p| {
            (p.qt0, p.qt1, p.qt2, p.qt3) = (q[0], q[1], q[2], q[3]);
            if k == ENTRY_BURN {
                // The burn ends when the speed is down to |v_T| (`braked`, read at the
                // next period's start). Aimed, the supervisor sets |v_T| just over the
                // speed on the cut (the speed only falls in the burn, so the cut holds),
                // and until then at the slowest cut-off, also when a prediction fails.
                // Its direction is the steering's v_T's; the steering's own |v_T| is
                // the re-entry speed, so near the burn's end v − v_T differs in the two
                // (the velocity's weight, 1e-4, mainly holds the throttle at 1).
                let speed = (x[S.u] * x[S.u] + x[S.v] * x[S.v] + x[S.w] * x[S.w]).sqrt();
                let v = match (aiming, entry) {
                    (Aiming::StopPoint, _) => entry_velocity(x, entry_speed, entry_angle),
                    (Aiming::Predicted, aim) => {
                        let (target, cut) = aim.map_or_else(
                            || (entry_velocity(x, entry_speed, entry_angle), false),
                            |a| (a.target, a.cut),
                        );
                        let size = if cut {
                            speed + 1.0
                        } else {
                            CUT_OFF_SLOWEST * entry_speed
                        };
                        let n = target.iter().map(|c| c * c).sum::<f64>().sqrt().max(1e-9);
                        target.map(|c| c * size / n)
                    }
                };
                (p.vt_n, p.vt_e, p.vt_d) = (v[0], v[1], v[2]);
            }
            if k == LANDING {
                // The landing burn's velocity penalty weighs the fall alone: the drift is
                // the attitude's to take off (guided), as the stage lights with 90-140 m/s
                // of it, and a penalty on it drove the throttle up to brake the drift
                // through the tilted thrust, braking the fall with it: the stage then
                // stopped above the pad on its 57 % floor and climbed away.
                let (vn, ve, _) = world_velocity(x);
                (p.vt_n, p.vt_e) = (vn, ve);
            }
        })
    });
    let mut truth = flown(&burn);
    let mut trajectory = Trajectory::with_capacity(
        (mission.horizon / STEP) as usize + 2,
        Rocket::ANGLE_STATES,
        &Rocket::PENALTY_TERM_NAMES,
    );
    let mut entered = [None; 5];
    let mut entry_state = [None; 5];
    let (mut x, mut t0) = (mission.start(), 0.0);
    let mut reached = 0;
    loop {
        let k = flop.inner.current();
        // Every phase entered since the last stretch, those passed through included.
        for j in reached..=k {
            entered[j] = Some(t0);
            entry_state[j] = Some((
                -x[S.down],
                (x[S.u] * x[S.u] + x[S.v] * x[S.v] + x[S.w] * x[S.w]).sqrt(),
            ));
        }
        reached = k + 1;
        (truth.params.engines, truth.params.fins) = (PHASE_ENGINES[k], PHASE_FINS[k]);
        let resumed = !trajectory.t.is_empty();
        let mut stretch = Stretch {
            plant: &truth,
            trajectory: &mut trajectory,
            phase: k,
            skip_first: resumed,
            last: None,
            down: false,
        };
        // The run resumed where the last stretch ended, on the same clock.
        let mut sim = config(mission.horizon - t0);
        sim.start = t0;
        simulate_into(
            &truth,
            &mut flop,
            x,
            &Rocket::default_cost(),
            &SVector::zeros(),
            &sim,
            &Default::default(),
            &mut stretch,
        )
        .map_err(LandingError::from)?;
        let down = stretch.down;
        let Some((t, last, now)) = stretch.last else {
            break;
        };
        if down {
            break;
        }
        // The horizon, or a stretch too short to move on: the run is over.
        if now == k || t >= mission.horizon - STEP {
            break;
        }
        (x, t0) = (last, t);
    }
    // Each phase's peak specific forces, with the phase's engines and fins.
    let (mut peak_axial, mut peak_lateral) = ([0.0f64; 5], [0.0f64; 5]);
    for ((x, u), &k) in trajectory
        .x
        .iter()
        .zip(&trajectory.u)
        .zip(&trajectory.phase)
    {
        (truth.params.engines, truth.params.fins) = (PHASE_ENGINES[k], PHASE_FINS[k]);
        let (along, across) = landing::specific_force(&truth, x, u);
        peak_axial[k] = peak_axial[k].max(along);
        peak_lateral[k] = peak_lateral[k].max(across);
    }
    let down = trajectory
        .x
        .last()
        .is_some_and(|x| landing::base_altitude(&truth, x) <= 0.0);
    let mut touchdown = down.then(|| {
        let empty = Trajectory::with_capacity(0, Rocket::ANGLE_STATES, &Rocket::PENALTY_TERM_NAMES);
        let mut burn = burn.clone();
        burn.fuel = mission.fuel;
        let mut touchdown =
            landing::measure(&truth, &burn, std::mem::replace(&mut trajectory, empty));
        // The peaks over every phase, each with its own engines.
        touchdown.peak_axial = peak_axial.iter().copied().fold(0.0, f64::max);
        touchdown.peak_lateral = peak_lateral.iter().copied().fold(0.0, f64::max);
        touchdown
    });
    let trajectory = match touchdown {
        Some(ref mut t) => std::mem::replace(
            &mut t.trajectory,
            Trajectory::with_capacity(0, Rocket::ANGLE_STATES, &Rocket::PENALTY_TERM_NAMES),
        ),
        None => trajectory,
    };
    Ok(MissionResult {
        entered,
        entry_state,
        peak_axial,
        peak_lateral,
        touchdown,
        trajectory,
    })
}
