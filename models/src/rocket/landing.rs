//! The landing burn: the last phase of thesis §5.3 (eq 134), from the engine's
//! ignition to touchdown: its settings, the penalties FLOP flies it with, the guidance,
//! the touchdown's figures and limits. [`super::flight`] flies it with either pilot.
//!
//! The stage falls engines first, upright. Its penalties are:
//! - the attitude, upright (1 − ⟨q, q_T⟩²);
//! - the velocity against a schedule: no horizontal speed, and a down speed of
//!   √(v_touch² + 2 a_ref h_base), a constant deceleration a_ref that reaches v_touch as
//!   the base reaches the pad;
//! - the rates.
//!
//! Every control period a supervisor leans the attitude target towards the horizontal
//! acceleration that brings the drift and the offset from the pad to rest
//! ([`super::guidance::guided_attitude`]): a penalty on the horizontal velocity alone does not reach the
//! gimbal (`docs/theory.md` §24).
//!
//! The engines cannot throttle below [`MIN_THROTTLE`], so the stage cannot hover and the
//! burn must be timed; the schedule does the timing ([`ignition_altitude`]).

use flop_runtime::{
    FlopError, PhaseError, Plant, Recorder, SVector, Sample, SimConfig, SimError, Trajectory,
};

use crate::checks::{above, finite, non_negative, positive, within, BadSetting};

use super::S;
use super::{pitched, M, N};
use crate::rigid_bodies::{rigid_body, Rocket, RocketParams};

/// The Merlin's deepest throttle (57 % in 2023's sources; 40 % in older ones).
pub const MIN_THROTTLE: f64 = 0.57;
/// The gimbal's limit (rad): ±5° (not public; the figure simulations use).
pub const GIMBAL_LIMIT: f64 = 5.0 * std::f64::consts::PI / 180.0;
/// The cold-gas thrusters' torque limit (N m): 4 kN at 24 m from the centre of gravity
/// (assumed; no public figure).
pub const COLD_GAS_TORQUE: f64 = 1.0e5;
/// The grid fins' deflection limit (rad): ±20° (assumed).
pub const FIN_LIMIT: f64 = 20.0 * std::f64::consts::PI / 180.0;
/// The integration step (s).
pub const STEP: f64 = 0.01;
/// The control period (s): 20 Hz.
pub const CONTROL_PERIOD: f64 = 0.05;

/// A landing burn: where the stage is when its engine lights, and the weather.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "studies", serde(deny_unknown_fields))]
pub struct Landing {
    /// The altitude of the centre of gravity (m).
    pub altitude: f64,
    /// The speed down (m/s).
    pub descent_speed: f64,
    /// The horizontal velocity, north and east (m/s).
    pub drift: (f64, f64),
    /// Where the stage is, north and east of the pad (m).
    pub offset: (f64, f64),
    /// Its tilt from upright, towards north (rad).
    pub tilt: f64,
    /// The propellant left (kg).
    pub fuel: f64,
    /// The wind: the velocity the air moves with, north and east (m/s).
    pub wind: (f64, f64),
    /// The run's longest length (s).
    pub horizon: f64,
    /// How the stage differs from the controller's model of it.
    pub uncertainty: Uncertainty,
    /// The controller's settings.
    pub tuning: LandingTuning,
}

/// How the flown stage differs from the model the controller uses: factors on its dry
/// mass, its axial and its cross-flow force coefficients, and its engine's thrust (1:
/// as modelled).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "studies", serde(deny_unknown_fields))]
pub struct Uncertainty {
    /// On the dry mass.
    pub dry_mass: f64,
    /// On the axial force coefficients.
    pub axial: f64,
    /// On the cross-flow drag coefficient.
    pub cross: f64,
    /// On the thrust, at sea level and in vacuum (the mass flow kept).
    pub thrust: f64,
}

impl Default for Uncertainty {
    fn default() -> Self {
        Uncertainty {
            dry_mass: 1.0,
            axial: 1.0,
            cross: 1.0,
            thrust: 1.0,
        }
    }
}

/// The landing controller's penalties.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "studies", serde(deny_unknown_fields))]
pub struct LandingTuning {
    /// The schedule's deceleration a_ref (m/s²).
    pub deceleration: f64,
    /// The schedule's speed at touchdown (m/s).
    pub touchdown_speed: f64,
    /// The attitude's weight.
    pub attitude: f64,
    /// The velocity's weight.
    pub velocity: f64,
    /// The rates' weight.
    pub rates: f64,
    /// The weight of the distance to the pad.
    pub position: f64,
    /// Δτ (s).
    pub dtau: f64,
    /// The input weights R of the throttle, the gimbal's angles and the cold-gas
    /// torques.
    pub input_weights: (f64, f64, f64),
    /// The guidance's time constant τ (s): it asks for the horizontal acceleration
    /// −(v_h + p_h / τ) · 2/τ, which brings the drift and the offset to rest together
    /// (a loop with poles (−1 ± i)/τ, damped at ζ = 0.71).
    pub guidance_time: f64,
    /// How the guidance turns the offset and the drift into an acceleration.
    pub law: GuidanceLaw,
    /// The largest tilt the guidance asks for (rad).
    pub max_tilt: f64,
    /// The fastest the guidance asks the stage to close on the pad (m/s): the offset's
    /// pull p_h / τ is bounded by it, so that a stage far off is not thrown at the pad.
    pub approach_speed: f64,
    /// Below this height of the base (m) the largest tilt shrinks in proportion, to 0
    /// at the pad: the last metres are flown upright.
    pub upright_below: f64,
}

/// The landing guidance's law for the horizontal acceleration it asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "studies", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "studies", serde(rename_all = "kebab-case"))]
pub enum GuidanceLaw {
    /// −(v_h + p_h / τ) · 2/τ, the pull of the offset bounded by the approach speed: a
    /// loop with poles (−1 ± i)/τ, for a stage lit over the pad.
    Damped,
    /// −(4 / t_go)(v_h + 1.5 p_h / t_go) = −6 p_h / t_go² − 4 v_h / t_go, t_go the
    /// schedule's time to go: the zero-effort-miss law, which plans the divert over the
    /// whole burn, for a stage lit with a large drift; the offset's pull bounded by the
    /// approach speed and given up in the last τ (then −4 v_h / τ).
    TimeToGo,
}

impl Default for LandingTuning {
    fn default() -> Self {
        LandingTuning {
            deceleration: 14.0,
            touchdown_speed: 1.5,
            attitude: 1.0e3,
            velocity: 1.0e-2,
            rates: 1.0e2,
            position: 0.0,
            dtau: 1.0,
            input_weights: (1.0, 1.0e2, 1.0e-10),
            guidance_time: 6.0,
            law: GuidanceLaw::Damped,
            max_tilt: 10f64.to_radians(),
            approach_speed: 10.0,
            upright_below: 50.0,
        }
    }
}

impl Landing {
    /// The burn we take as the thesis's last phase: the stage falls upright at 230 m/s,
    /// straight over the pad, with 7 t of propellant, and its engine lights where the
    /// schedule's speed is its own, 1,906 m ([`ignition_altitude`]; a Falcon 9's landing
    /// burn starts near 295 m/s and lasts 27 s, webcast telemetry).
    pub fn nominal() -> Landing {
        let tuning = LandingTuning::default();
        Landing {
            altitude: ignition_altitude(230.0, 7000.0, &tuning),
            descent_speed: 230.0,
            drift: (0.0, 0.0),
            offset: (0.0, 0.0),
            tilt: 0.0,
            fuel: 7000.0,
            wind: (0.0, 0.0),
            horizon: 120.0,
            uncertainty: Uncertainty::default(),
            tuning,
        }
    }

    /// Checks the settings: finite, an altitude of 20 m-30 km, a descent speed of 0-1.5
    /// km/s, a tilt under 30°, propellant of 0-30 t, a wind under 40 m/s, a horizon of
    /// 0-600 s, the tuning's weights ≥ 0 and its Δτ, deceleration and speed > 0, its
    /// largest tilt under 60°.
    pub fn check(&self) -> Result<(), LandingError> {
        within("altitude", self.altitude, 20.0, 30_000.0, " m")?;
        within("descent_speed", self.descent_speed, 0.0, 1500.0, " m/s")?;
        finite("drift[0]", self.drift.0)?;
        finite("drift[1]", self.drift.1)?;
        finite("offset[0]", self.offset.0)?;
        finite("offset[1]", self.offset.1)?;
        if !(self.tilt.is_finite() && self.tilt.abs() < 30f64.to_radians()) {
            return Err(BadSetting::new(
                "tilt",
                format!("must be under 30° (0.52 rad), found {} rad", self.tilt),
            )
            .into());
        }
        within("fuel", self.fuel, 0.0, 30_000.0, " kg")?;
        if !(self.wind.0.hypot(self.wind.1) < 40.0) {
            return Err(BadSetting::new(
                "wind",
                format!("must be under 40 m/s in size, found {:?}", self.wind),
            )
            .into());
        }
        above("horizon", self.horizon, 0.0, 600.0, " s")?;
        let u = &self.uncertainty;
        for (key, f) in [
            ("uncertainty.dry_mass", u.dry_mass),
            ("uncertainty.axial", u.axial),
            ("uncertainty.cross", u.cross),
            ("uncertainty.thrust", u.thrust),
        ] {
            within(key, f, 0.5, 1.5, " (a factor on the model)")?;
        }
        self.tuning.check().map_err(|e| e.within("tuning"))?;
        Ok(())
    }
}

impl LandingTuning {
    /// Checks the settings: the weights finite and ≥ 0; the deceleration, touchdown
    /// speed, Δτ, input weights, guidance time, largest tilt, approach speed and upright
    /// height finite and > 0; the largest tilt under 60°.
    pub fn check(&self) -> Result<(), BadSetting> {
        for (key, w) in [
            ("attitude", self.attitude),
            ("velocity", self.velocity),
            ("rates", self.rates),
            ("position", self.position),
        ] {
            non_negative(key, w)?;
        }
        let (ra, rb, rc) = self.input_weights;
        for (key, v) in [
            ("deceleration", self.deceleration),
            ("touchdown_speed", self.touchdown_speed),
            ("dtau", self.dtau),
            ("input_weights[0]", ra),
            ("input_weights[1]", rb),
            ("input_weights[2]", rc),
            ("guidance_time", self.guidance_time),
            ("approach_speed", self.approach_speed),
            ("upright_below", self.upright_below),
        ] {
            positive(key, v)?;
        }
        above(
            "max_tilt",
            self.max_tilt,
            0.0,
            60f64.to_radians(),
            " rad (under 60°)",
        )?;
        Ok(())
    }
}

/// The altitude of the centre of gravity (m) at which the schedule's speed is
/// `speed`, with `fuel` kg of propellant aboard, upright: the base's height
/// (v² − v_touch²)/(2 a_ref) over the pad, plus the centre of gravity's height over the
/// base.
pub fn ignition_altitude(speed: f64, fuel: f64, tuning: &LandingTuning) -> f64 {
    let p = Rocket::default().params;
    let x_cg = rigid_body::centre_of_gravity(p.m_dry, p.x_dry, fuel, p.x_fuel);
    let v_touch = tuning.touchdown_speed;
    (x_cg - p.x_engine) + (speed * speed - v_touch * v_touch) / (2.0 * tuning.deceleration)
}

/// The touchdown limits a landing must meet (assumed: the legs' limits are not public;
/// SpaceX aimed at 2 m/s, "4.5 mph", before CRS-5, and a lateral speed tipped a stage
/// over in April 2015).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TouchdownLimits {
    /// The largest speed down (m/s).
    pub vertical_speed: f64,
    /// The largest horizontal speed (m/s).
    pub horizontal_speed: f64,
    /// The largest tilt from upright (rad).
    pub tilt: f64,
    /// The largest body rate (rad/s).
    pub rate: f64,
    /// The largest distance from the pad (m): the landing zone's 86 m circle.
    pub miss: f64,
}

/// 3 m/s down, 1 m/s across, 5° of tilt, 3°/s, within 43 m of the pad's centre.
pub const LIMITS: TouchdownLimits = TouchdownLimits {
    vertical_speed: 3.0,
    horizontal_speed: 1.0,
    tilt: 5.0 * std::f64::consts::PI / 180.0,
    rate: 3.0 * std::f64::consts::PI / 180.0,
    miss: 43.0,
};

/// Why a landing (or a whole descent) could not be flown.
#[derive(Debug, thiserror::Error)]
pub enum LandingError {
    /// A setting out of range, named by its key.
    #[error(transparent)]
    Setting(#[from] BadSetting),
    /// A controller refused a setting or a step.
    #[error("the landing failed: {0}")]
    Controller(#[from] FlopError),
    /// The whole descent's phases could not be scheduled.
    #[error("the descent's phases: {0}")]
    Phases(#[from] PhaseError),
    /// The simulation stopped (a controller's error, a divergence, settings the
    /// simulator refused): the simulator's error, whatever its controller's type.
    #[error("the landing failed: {0}")]
    Sim(Box<dyn std::error::Error + Send + Sync>),
}

impl<E: std::error::Error + Send + Sync + 'static> From<SimError<E>> for LandingError {
    fn from(e: SimError<E>) -> Self {
        LandingError::Sim(Box::new(e))
    }
}

/// The Hamilton product a ⊗ b of two quaternions (scalar first).
pub(super) fn hamilton(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// The plant with the landing's penalties set.
pub fn plant(landing: &Landing) -> Rocket {
    let mut plant = Rocket::default();
    let p = &mut plant.params;
    let up = pitched(std::f64::consts::FRAC_PI_2);
    (p.qt0, p.qt1, p.qt2, p.qt3) = (up[0], up[1], up[2], up[3]);
    let t = &landing.tuning;
    (p.w_att, p.w_vel, p.w_rate, p.w_pos) = (t.attitude, t.velocity, t.rates, t.position);
    (p.vt_n, p.vt_e, p.vt_d) = (0.0, 0.0, t.touchdown_speed);
    p.a_ref = t.deceleration;
    p.h_pad = 0.0;
    p.wind_n = landing.wind.0;
    p.wind_e = landing.wind.1;
    p.engines = 1.0;
    plant
}

/// The stage as flown: the controller's plant with the landing's uncertainty applied.
pub fn flown(landing: &Landing) -> Rocket {
    let mut truth = plant(landing);
    let (p, u) = (&mut truth.params, &landing.uncertainty);
    p.m_dry *= u.dry_mass;
    p.c_axial_base *= u.axial;
    p.c_axial_nose *= u.axial;
    p.c_cross *= u.cross;
    // The same flow at a different thrust: the specific impulse scales with it.
    p.thrust_vac *= u.thrust;
    p.thrust_sl *= u.thrust;
    p.isp_vac *= u.thrust;
    truth
}

/// The simulation's settings: the step, the control period and the actuators' limits.
pub fn config(horizon: f64) -> SimConfig<M> {
    let mut sim = SimConfig::new(horizon, STEP);
    sim.control_period = CONTROL_PERIOD;
    sim.u_min = SVector::from([
        MIN_THROTTLE,
        -GIMBAL_LIMIT,
        -GIMBAL_LIMIT,
        -COLD_GAS_TORQUE,
        -COLD_GAS_TORQUE,
        -COLD_GAS_TORQUE,
        -FIN_LIMIT,
        -FIN_LIMIT,
    ]);
    sim.u_max = SVector::from([
        1.0,
        GIMBAL_LIMIT,
        GIMBAL_LIMIT,
        COLD_GAS_TORQUE,
        COLD_GAS_TORQUE,
        COLD_GAS_TORQUE,
        FIN_LIMIT,
        FIN_LIMIT,
    ]);
    sim
}

/// The state at ignition.
pub fn start(landing: &Landing) -> SVector<f64, N> {
    let q = pitched(std::f64::consts::FRAC_PI_2 - landing.tilt);
    let mut x = SVector::<f64, N>::zeros();
    (x[S.north], x[S.east], x[S.down]) = (landing.offset.0, landing.offset.1, -landing.altitude);
    (x[S.q0], x[S.q1], x[S.q2], x[S.q3]) = (q[0], q[1], q[2], q[3]);
    let (u, v, w) = rigid_body::to_body(
        q[0],
        q[1],
        q[2],
        q[3],
        landing.drift.0,
        landing.drift.1,
        landing.descent_speed,
    );
    (x[S.u], x[S.v], x[S.w]) = (u, v, w);
    x[S.fuel] = landing.fuel;
    // The engine lit at its lowest throttle, the gimbal centred.
    x[S.throttle] = MIN_THROTTLE;
    x
}

/// The altitude of the engines' base in state `x`.
pub fn base_altitude(plant: &Rocket, x: &SVector<f64, N>) -> f64 {
    base_height(&plant.params, x)
}

/// The altitude of the engines' base in state `x` of a stage with parameters `p`.
pub fn base_height(p: &RocketParams, x: &SVector<f64, N>) -> f64 {
    let x_cg = rigid_body::centre_of_gravity(p.m_dry, p.x_dry, x[S.fuel], p.x_fuel);
    let (_, _, down) = rigid_body::to_world(
        x[S.q0],
        x[S.q1],
        x[S.q2],
        x[S.q3],
        p.x_engine - x_cg,
        0.0,
        0.0,
    );
    -(x[S.down] + down)
}

/// What a landing measured at touchdown: the first sample with the base at or below
/// the pad.
#[derive(Clone, Debug)]
pub struct Touchdown {
    /// When (s after the run's start: the ignition for a landing burn, the flip for the
    /// whole descent).
    pub time: f64,
    /// The speed down (m/s).
    pub vertical_speed: f64,
    /// The horizontal speed (m/s).
    pub horizontal_speed: f64,
    /// The body axis's angle from upright (rad).
    pub tilt: f64,
    /// The body rates' magnitude (rad/s).
    pub rate: f64,
    /// The horizontal distance from the pad (m).
    pub miss: f64,
    /// The propellant burnt (kg).
    pub fuel_used: f64,
    /// The largest specific force along the body axis, in g.
    pub peak_axial: f64,
    /// The largest specific force across it, in g.
    pub peak_lateral: f64,
    /// The run.
    pub trajectory: Trajectory<N, M>,
}

impl Touchdown {
    /// The touchdown in one line: when, the speeds, the tilt, the miss, the propellant
    /// burnt, the peak axial load, and whether it is within [`LIMITS`].
    pub fn summary(&self) -> String {
        format!(
            "touchdown after {:.1} s: {:.2} m/s down, {:.2} m/s across, tilt {:.2}°, {:.1} m off, {:.0} kg burnt, peak {:.2} g axial; within the limits: {}",
            self.time,
            self.vertical_speed,
            self.horizontal_speed,
            self.tilt.to_degrees(),
            self.miss,
            self.fuel_used,
            self.peak_axial,
            self.within(&LIMITS)
        )
    }

    /// Whether every figure is within `limits`.
    pub fn within(&self, limits: &TouchdownLimits) -> bool {
        self.vertical_speed <= limits.vertical_speed
            && self.horizontal_speed <= limits.horizontal_speed
            && self.tilt <= limits.tilt
            && self.rate <= limits.rate
            && self.miss <= limits.miss
    }
}

/// A recorder that keeps the run and ends it at touchdown.
pub(super) struct UntilTouchdown<'a> {
    pub(super) plant: &'a Rocket,
    pub(super) trajectory: Trajectory<N, M>,
    pub(super) down: bool,
}

impl Recorder<N, M> for UntilTouchdown<'_> {
    fn record(&mut self, sample: &Sample<'_, N, M>) {
        self.trajectory.record(sample);
        self.down = base_altitude(self.plant, &sample.x) <= 0.0;
    }

    fn finished(&self) -> bool {
        self.down
    }
}

/// The specific force (the body's acceleration less gravity's, v̇ + ω × v − g_b) along
/// the body's axis and across it, in g, at state `x` under input `u`.
pub fn specific_force(plant: &Rocket, x: &SVector<f64, N>, u: &SVector<f64, M>) -> (f64, f64) {
    let g0 = plant.params.g0;
    let f = plant.dynamics(x, u);
    let (p, q, r) = (x[S.p], x[S.q], x[S.r]);
    let (vx, vy, vz) = (x[S.u], x[S.v], x[S.w]);
    let (gx, gy, gz) = rigid_body::to_body(x[S.q0], x[S.q1], x[S.q2], x[S.q3], 0.0, 0.0, g0);
    let sx = f[7] + q * vz - r * vy - gx;
    let sy = f[8] + r * vx - p * vz - gy;
    let sz = f[9] + p * vy - q * vx - gz;
    (sx.abs() / g0, sy.hypot(sz) / g0)
}

/// The touchdown's figures from the run.
pub(super) fn measure(
    plant: &Rocket,
    landing: &Landing,
    trajectory: Trajectory<N, M>,
) -> Touchdown {
    let (mut axial, mut lateral) = (0.0f64, 0.0f64);
    for (x, u) in trajectory.x.iter().zip(&trajectory.u) {
        let (along, across) = specific_force(plant, x, u);
        axial = axial.max(along);
        lateral = lateral.max(across);
    }
    // A touchdown was recorded, so the run has at least that sample.
    let last = trajectory.x.last().copied().unwrap_or_default();
    let time = trajectory.t.last().copied().unwrap_or(0.0);
    let (vn, ve, vd) = rigid_body::to_world(
        last[S.q0], last[S.q1], last[S.q2], last[S.q3], last[S.u], last[S.v], last[S.w],
    );
    let (_, _, up_axis) = rigid_body::to_world(
        last[S.q0], last[S.q1], last[S.q2], last[S.q3], 1.0, 0.0, 0.0,
    );
    Touchdown {
        time,
        vertical_speed: vd,
        horizontal_speed: vn.hypot(ve),
        tilt: (-up_axis).clamp(-1.0, 1.0).acos(),
        rate: (last[S.p] * last[S.p] + last[S.q] * last[S.q] + last[S.r] * last[S.r]).sqrt(),
        miss: last[S.north].hypot(last[S.east]),
        fuel_used: landing.fuel - last[S.fuel],
        peak_axial: axial,
        peak_lateral: lateral,
        trajectory,
    }
}
