//! The cart-pole swing-up of thesis §2.8 (eq 90-98): the plant, FLOP's S-weighted law
//! with the three-Gaussian potential, the energy-based swing-up baseline with an LQR
//! catch, the thesis's four cases and a seeded Monte Carlo campaign.
//!
//! What the thesis lost and what we chose (the reasons and the measurements are in
//! `docs/models/cartpole.md`):
//! - Table 2 (masses, length) is lost. We keep the values of the DSL sketch: a 1 kg cart
//!   and a 0.1 kg point mass on a 0.5 m massless rod, the model of eq 90. A scan of 48
//!   mass/length combinations found none for which FLOP with Table 3 moves the cart
//!   only the thesis's 20 cm; these swing up robustly. Nor did the committed scan of
//!   72 plants, force limits and Q₂₂, with the uniform rod [`CartPoleRod`] beside the
//!   point mass (`examples/cartpole_plants.rs`): the catch moves the cart in every one.
//! - Scenario files set the plant's parameters, the pendulum, S, and FLOP's actuator
//!   lag (`cartpole_cli::run_of`).
//! - Table 3 is partly garbled: we read Q = diag(10, ·, 8, ·), S = diag(24, 100, 22, ·),
//!   R = 1, k = [80, 4, 4], α = [0.125, 50, 50], where · is a lost cell. We take
//!   Q₂₂ = 20, Q₄₄ = 0 and S₄₄ = 5, and Δτ = 0.26 s. S₄₄ (the weight on θ̈) must be
//!   positive: with S₄₄ = 0 the upright is unstable for every Δτ (a test shows it).

use std::f64::consts::PI;

use flop_runtime::angles::plant_near_target;
use flop_runtime::plant;
use flop_runtime::{
    lqr_design, simulate_with, Controller, CostSpec, Disturbance, DisturbanceKind, FlopController,
    FlopError, LinearFeedback, Nmpc, NmpcError, NmpcSettings, Perturbations, Plant, SMatrix,
    SVector, SensorNoise, SimConfig, SimError, Trajectory,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

plant! {
    /// Cart-pole on a rail (thesis §2.8, eq 90-92): a point mass `m_pole` on a massless
    /// rod of length `l`, θ = 0 upright, pushed by the horizontal force `force` on the cart.
    pub CartPole {
        params {
            m_cart: 1.0,          // cart mass [kg]
            m_pole: 0.1,          // pole mass [kg]
            l: 0.5,               // pole length [m]
            g: 9.81,              // gravity [m/s²]
            k1: 80.0, k2: 4.0, k3: 4.0,   // eq 95 heights (Table 3)
            a1: 0.125, a2: 50.0, a3: 50.0, // eq 95 widths (Table 3)
        }
        state { x, theta: angle, v, omega }
        input { force }
        dynamics {
            let s = theta.sin();
            let c = theta.cos();
            let den = m_cart + m_pole * s.powi(2);
            der(x) = v;
            der(theta) = omega;
            der(v) = (force + m_pole * s * (l * omega.powi(2) - g * c)) / den;
            der(omega) = (g * s - c * der(v)) / l;
        }
        cost {
            target { x: 0.0, theta: 0.0, v: 0.0, omega: 0.0 }
            Q = diag(10.0, 20.0, 8.0, 0.0);
            S = diag(24.0, 100.0, 22.0, 5.0);
            R = diag(1.0);
            // eq 95: attractive at upright, repulsive at hanging (both ways round).
            penalty = -k1 * (-a1 * theta.powi(2)).exp()
                    + k2 * (-a2 * (theta + PI).powi(2)).exp()
                    + k3 * (-a3 * (theta - PI).powi(2)).exp();
            dtau = 0.26;
        }
    }
}

plant! {
    /// Cart-pole with a distributed-mass pendulum: a uniform rod of mass `m_pole` and
    /// length `l` (centre of mass at l/2, inertia m l²/3 about the hinge), θ = 0 upright.
    /// From the Lagrangian with the centre of mass at distance d and hinge inertia J:
    /// (M + m) ẍ + m d cos θ θ̈ − m d sin θ θ̇² = u and J θ̈ + m d cos θ ẍ − m g d sin θ = 0;
    /// with d = l/2 and m d²/J = 3/4 these solve to the two rates below (the point mass,
    /// [`CartPole`], is d = l and m d²/J = 1). The parameters and the cost are
    /// [`CartPole`]'s.
    pub CartPoleRod {
        params {
            m_cart: 1.0,          // cart mass [kg]
            m_pole: 0.1,          // rod mass [kg]
            l: 0.5,               // rod length [m]
            g: 9.81,              // gravity [m/s²]
            k1: 80.0, k2: 4.0, k3: 4.0,   // eq 95 heights (Table 3)
            a1: 0.125, a2: 50.0, a3: 50.0, // eq 95 widths (Table 3)
        }
        state { x, theta: angle, v, omega }
        input { force }
        dynamics {
            let s = theta.sin();
            let c = theta.cos();
            // M + m − (3/4) m cos²θ
            let den = m_cart + 0.25 * m_pole + 0.75 * m_pole * s.powi(2);
            der(x) = v;
            der(theta) = omega;
            der(v) = (force + m_pole * s * (0.5 * l * omega.powi(2) - 0.75 * g * c)) / den;
            // θ̈ = (m d / J)(g sin θ − cos θ ẍ), m d / J = 3/(2 l)
            der(omega) = 1.5 * (g * s - c * der(v)) / l;
        }
        cost {
            target { x: 0.0, theta: 0.0, v: 0.0, omega: 0.0 }
            Q = diag(10.0, 20.0, 8.0, 0.0);
            S = diag(24.0, 100.0, 22.0, 5.0);
            R = diag(1.0);
            penalty = -k1 * (-a1 * theta.powi(2)).exp()
                    + k2 * (-a2 * (theta + PI).powi(2)).exp()
                    + k3 * (-a3 * (theta - PI).powi(2)).exp();
            dtau = 0.26;
        }
    }
}

/// The cart-pole's states by name (the point mass's and the rod's alike), for
/// `x[S.theta]` rather than `x[1]`.
pub(crate) const S: CartPoleStates = CartPole::STATE;

/// FLOP's actuator time constant τ of the thesis's cases 1-4, in seconds.
pub const FLOP_LAG: f64 = 0.1;
/// The energy method's actuator time constant (thesis §2.8.2), in seconds.
pub const ENERGY_LAG: f64 = 0.01;
/// The force limit u_max, in newtons: the thesis's 5 N of the comparison, used for
/// every case so that the two controllers are held to the same limits.
pub const FORCE_LIMIT: f64 = 5.0;
/// The energy method's switch to the LQR catch, |θ| < 30° (thesis §2.8.2).
pub const SWITCH_ANGLE: f64 = PI / 6.0;
/// The integrator step, in seconds.
pub const STEP: f64 = 1e-3;
/// The control period (100 Hz), in seconds.
pub const CONTROL_PERIOD: f64 = 1e-2;
/// The horizon of every case, in seconds.
pub const HORIZON: f64 = 30.0;
/// The upright band: |θ| below this (rad) ...
pub const UPRIGHT_ANGLE: f64 = 5.0 * PI / 180.0;
/// ... and |θ̇| below this (rad/s) ...
pub const UPRIGHT_RATE: f64 = 0.5;
/// ... held for this long (s) counts as upright.
pub const UPRIGHT_HOLD: f64 = 2.0;
/// Case 4: the time of the impulse disturbance, in seconds (thesis: t = 15 s).
pub const IMPULSE_TIME: f64 = 15.0;
/// Case 4: the jump of θ̇ the impulse causes, in rad/s.
pub const IMPULSE_RATE: f64 = 1.0;

/// θ wrapped into [−π, π): θ is an angle state (`theta: angle`), which every
/// controller, the running cost and the success test measure modulo a turn, as an
/// encoder does; the potential of eq 95 is defined on that turn.
pub fn wrap_angle(theta: f64) -> f64 {
    flop_runtime::angles::wrap_angle(theta)
}

/// The pendulum on the cart: the point mass of eq 90 or a uniform rod. Both plants have
/// the same parameters ([`CartPoleParams`]); the rod's are converted by [`rod_params`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Pendulum {
    /// A point mass at the end of a massless rod ([`CartPole`], eq 90).
    #[default]
    PointMass,
    /// A uniform rod: centre of mass at l/2, inertia m l²/3 about the hinge
    /// ([`CartPoleRod`]).
    Rod,
}

impl Pendulum {
    /// Every pendulum with the name a scenario file gives it (`pendulum = "rod"`).
    pub const ALL: [(&'static str, Pendulum); 2] =
        [("point_mass", Pendulum::PointMass), ("rod", Pendulum::Rod)];

    /// The pendulum a scenario file names, `None` for an unknown name.
    pub fn named(name: &str) -> Option<Self> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, p)| *p)
    }

    /// The name a scenario file gives it.
    pub fn name(self) -> &'static str {
        match self {
            Pendulum::PointMass => "point_mass",
            Pendulum::Rod => "rod",
        }
    }

    /// The distance d from the hinge to the centre of mass (m) of a pendulum of length `l`.
    pub fn com(self, l: f64) -> f64 {
        match self {
            Pendulum::PointMass => l,
            Pendulum::Rod => 0.5 * l,
        }
    }

    /// The inertia J about the hinge (kg m²) of a pendulum of mass `m` and length `l`.
    pub fn inertia(self, m: f64, l: f64) -> f64 {
        match self {
            Pendulum::PointMass => m * l * l,
            Pendulum::Rod => m * l * l / 3.0,
        }
    }

    /// f(x, u) of the cart-pole with this pendulum and parameters `p`.
    pub fn dynamics(
        self,
        p: &CartPoleParams,
        x: &SVector<f64, 4>,
        u: &SVector<f64, 1>,
    ) -> SVector<f64, 4> {
        match self {
            Pendulum::PointMass => CartPole::new(*p).dynamics(x, u),
            Pendulum::Rod => CartPoleRod::new(rod_params(p)).dynamics(x, u),
        }
    }
}

/// The rod plant's parameters with the values of `p` (the two plants have the same).
pub fn rod_params(p: &CartPoleParams) -> CartPoleRodParams {
    CartPoleRodParams {
        m_cart: p.m_cart,
        m_pole: p.m_pole,
        l: p.l,
        g: p.g,
        k1: p.k1,
        k2: p.k2,
        k3: p.k3,
        a1: p.a1,
        a2: p.a2,
        a3: p.a3,
    }
}

/// FLOP's controller for the swing-up: the S-weighted law (eq 97) of the plant's cost.
pub fn flop_controller(plant: CartPole) -> Result<FlopController<CartPole, 4, 1>, FlopError> {
    FlopController::new(plant, CartPole::default_cost())
}

/// The energy-based swing-up with an LQR catch (thesis eq 98; Åström and Furuta,
/// "Swinging up a pendulum by energy control", Automatica 36, 2000):
/// u = −K (x − x_T) when |θ| < ε, else sat(μ (E − E_r) sign(θ̇ cos θ)), with the
/// pendulum's energy E = ½ J θ̇² + m g d cos θ (J the inertia about the hinge, d the
/// distance to the centre of mass: m l² and l for the point mass) and E_r = m g d its
/// value at rest upright.
#[derive(Clone, Debug)]
pub struct EnergySwingUp {
    /// The pendulum mass, length and gravity the controller assumes.
    pub model: CartPoleParams,
    /// The pendulum the controller assumes.
    pub pendulum: Pendulum,
    /// μ, in N/J.
    pub gain: f64,
    /// The switching angle ε, in rad.
    pub switch_angle: f64,
    /// The force limit of the pumping law, in N.
    pub force_limit: f64,
    /// The LQR catch.
    pub catch: LinearFeedback<4, 1>,
}

/// The weights of the energy method's LQR catch: Q = diag(1, 20, 1, 1), R = 1. Light on
/// the cart: with Table 3's x and ẋ weights (10, 8) the catch, 1-2 m off centre, saturates
/// at 5 N pulling the cart home and drops the pendulum (measured: no catch from θ0 = π).
pub fn catch_cost() -> CostSpec<4, 1> {
    let mut cost = CartPole::default_cost();
    cost.q = SMatrix::from_diagonal(&SVector::from([1.0, 20.0, 1.0, 1.0]));
    cost.s = SMatrix::zeros();
    cost
}

impl EnergySwingUp {
    /// The baseline for the given (controller's) point-mass plant and the 5 N limit
    /// ([`EnergySwingUp::for_plant`]).
    pub fn new(plant: &CartPole) -> Result<Self, FlopError> {
        Self::for_plant(&plant.params, Pendulum::PointMass, FORCE_LIMIT)
    }

    /// The baseline for the plant `model` with `pendulum` and the force limit
    /// `force_limit` (N): μ = u_max / (0.1 · 2 m g d), so the pump saturates while the
    /// energy error exceeds a tenth of the swing-up energy.
    pub fn for_plant(
        model: &CartPoleParams,
        pendulum: Pendulum,
        force_limit: f64,
    ) -> Result<Self, FlopError> {
        let design = match pendulum {
            Pendulum::PointMass => lqr_design(&CartPole::new(*model), &catch_cost())?,
            Pendulum::Rod => lqr_design(&CartPoleRod::new(rod_params(model)), &catch_cost())?,
        };
        let p = model;
        Ok(Self {
            model: *p,
            pendulum,
            gain: force_limit / (0.2 * p.m_pole * p.g * pendulum.com(p.l)),
            switch_angle: SWITCH_ANGLE,
            force_limit,
            catch: design.controller,
        })
    }

    /// E − E_r at the (wrapped) state.
    pub fn energy_error(&self, x: &SVector<f64, 4>) -> f64 {
        let p = &self.model;
        match self.pendulum {
            Pendulum::PointMass => {
                let e = 0.5 * p.m_pole * p.l * p.l * x[S.omega] * x[S.omega]
                    + p.m_pole * p.g * p.l * x[S.theta].cos();
                e - p.m_pole * p.g * p.l
            }
            Pendulum::Rod => {
                let (j, d) = (self.pendulum.inertia(p.m_pole, p.l), self.pendulum.com(p.l));
                0.5 * j * x[S.omega] * x[S.omega] + p.m_pole * p.g * d * (x[S.theta].cos() - 1.0)
            }
        }
    }
}

impl Controller<4, 1> for EnergySwingUp {
    type Error = FlopError;

    fn control(&mut self, t: f64, x: &SVector<f64, 4>) -> Result<SVector<f64, 1>, FlopError> {
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(FlopError::NonFiniteState { index, value });
        }
        let y = plant_near_target::<CartPole, 4, 1>(x, &SVector::zeros());
        if y[S.theta].abs() < self.switch_angle {
            return self.catch.control(t, &y);
        }
        let direction = (y[S.omega] * y[S.theta].cos()).signum();
        let u = self.gain * self.energy_error(&y) * direction;
        Ok(SVector::from(
            [u.clamp(-self.force_limit, self.force_limit)],
        ))
    }
}

/// The thesis's four FLOP cases (§2.8.2, Figure 9).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Case {
    /// Case 1: from rest hanging, θ0 = π.
    Hanging,
    /// Case 2: from rest at θ0 = π/2.
    Horizontal,
    /// Case 3: case 1 with the masses and the length each off by a random ±10 % the
    /// controller does not know (drawn from the seed).
    Perturbed(u64),
    /// Case 4: case 1 with an impulse on θ̇ once upright (t = 15 s).
    Impulse,
}

/// Which controller runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Law {
    /// FLOP's S-weighted law with the eq 95 potential, τ = 0.1 s.
    Flop,
    /// The energy method with the LQR catch, τ = 0.01 s.
    Energy,
    /// The NMPC baseline ([`nmpc_controller`]) with FLOP's cost, τ = 0.1 s as FLOP.
    Nmpc,
}

/// The NMPC baseline's prediction: intervals of one control period (10 ms).
pub const NMPC_INTERVALS: usize = 100;

/// The NMPC baseline's settings: [`NMPC_INTERVALS`] intervals of the control period,
/// one Euler step each, the force limit as input bounds, the terminal weight S of
/// Table 3 (FLOP's weight on the rates, here on the final state), at most 50 L-BFGS
/// iterations.
pub fn nmpc_settings(cost: &CostSpec<4, 1>) -> NmpcSettings<4, 1> {
    let mut settings = NmpcSettings::new(NMPC_INTERVALS, CONTROL_PERIOD, cost);
    settings.terminal = cost.s;
    settings.input_lower = SVector::from([-FORCE_LIMIT]);
    settings.input_upper = SVector::from([FORCE_LIMIT]);
    settings
}

/// The NMPC baseline for the swing-up: single shooting over 1 s with FLOP's cost
/// (Q, R and the eq 95 potential), its prediction measuring θ modulo a turn.
pub fn nmpc_controller(
    plant: CartPole,
    cost: CostSpec<4, 1>,
) -> Result<Nmpc<CartPole, 4, 1>, FlopError> {
    Nmpc::new(plant, cost, nmpc_settings(&cost))
}

/// The simulation settings of the study: RK4 at 1 ms, control at 100 Hz, the force
/// limit, and the horizon.
pub fn sim_config() -> SimConfig<1> {
    let mut config = SimConfig::new(HORIZON, STEP);
    config.control_period = CONTROL_PERIOD;
    config.u_max = SVector::from([FORCE_LIMIT]);
    config.u_min = SVector::from([-FORCE_LIMIT]);
    config
}

/// The settings of one run: the law and its cost, the initial state, the true plant,
/// the simulation settings and what perturbs the run.
#[derive(Clone, Debug)]
pub struct Run {
    /// The controller.
    pub law: Law,
    /// FLOP's cost (its weights, potential, Δτ); J is also scored with it.
    pub cost: CostSpec<4, 1>,
    /// Initial state [x, θ, ẋ, θ̇].
    pub x0: SVector<f64, 4>,
    /// The plant the controller assumes (the nominal plant).
    pub model: CartPoleParams,
    /// The pendulum, of the model and of the truth alike.
    pub pendulum: Pendulum,
    /// The plant that is simulated; the controller assumes [`Run::model`].
    pub truth: CartPoleParams,
    /// The actuator time constant τ (s) of the lag 1/(1 + τ s) from the command to the
    /// force: [`FLOP_LAG`] for FLOP and NMPC, [`ENERGY_LAG`] for the energy method.
    pub lag: f64,
    /// Horizon, steps and force limits.
    pub config: SimConfig<1>,
    /// Disturbances.
    pub disturbances: Vec<Disturbance>,
    /// Sensor noise, if any.
    pub noise: Option<SensorNoise<4>>,
}

impl Run {
    /// A nominal run from rest at θ0.
    pub fn from_angle(law: Law, theta0: f64) -> Self {
        Self {
            law,
            cost: CartPole::default_cost(),
            x0: SVector::from([0.0, theta0, 0.0, 0.0]),
            model: CartPoleParams::default(),
            pendulum: Pendulum::PointMass,
            truth: CartPoleParams::default(),
            lag: default_lag(law),
            config: sim_config(),
            disturbances: Vec::new(),
            noise: None,
        }
    }

    /// The run from rest at θ0 on the plant `model` with `pendulum` (the truth and the
    /// controller's model alike).
    pub fn from_angle_on(law: Law, theta0: f64, model: CartPoleParams, pendulum: Pendulum) -> Self {
        Self {
            model,
            pendulum,
            truth: model,
            ..Self::from_angle(law, theta0)
        }
    }

    /// The run of a thesis case under a law, on the default plant.
    pub fn case(law: Law, case: Case) -> Self {
        Self::case_on(law, case, CartPoleParams::default(), Pendulum::PointMass)
    }

    /// The run of a thesis case under a law on the plant `model` with `pendulum`; case 3
    /// perturbs `model`.
    pub fn case_on(law: Law, case: Case, model: CartPoleParams, pendulum: Pendulum) -> Self {
        let from = |theta0| Self::from_angle_on(law, theta0, model, pendulum);
        match case {
            Case::Hanging => from(PI),
            Case::Horizontal => from(PI / 2.0),
            Case::Perturbed(seed) => {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                Self {
                    truth: perturbed(&model, &mut rng),
                    ..from(PI)
                }
            }
            Case::Impulse => Self {
                disturbances: vec![Disturbance {
                    state: S.omega,
                    kind: DisturbanceKind::Impulse {
                        time: IMPULSE_TIME,
                        magnitude: IMPULSE_RATE,
                    },
                }],
                ..from(PI)
            },
        }
    }

    /// The actuator time constant of the run, in seconds ([`Run::lag`]).
    pub fn actuator_lag(&self) -> f64 {
        self.lag
    }

    /// Simulates the run.
    pub fn simulate(&self) -> Result<Trajectory<4, 1>, RunError> {
        match self.pendulum {
            Pendulum::PointMass => {
                self.simulate_on(CartPole::new(self.model), CartPole::new(self.truth))
            }
            Pendulum::Rod => self.simulate_on(
                CartPoleRod::new(rod_params(&self.model)),
                CartPoleRod::new(rod_params(&self.truth)),
            ),
        }
    }

    /// Simulates the run on `truth` with a controller that assumes `nominal`.
    fn simulate_on<P: Plant<4, 1>>(
        &self,
        nominal: P,
        truth: P,
    ) -> Result<Trajectory<4, 1>, RunError> {
        let extras = Perturbations {
            actuator_lag: SVector::from([self.lag]),
            disturbances: self.disturbances.clone(),
            noise: self.noise,
        };
        let (cost, config, u_t) = (&self.cost, &self.config, SVector::zeros());
        Ok(match self.law {
            Law::Flop => {
                let mut c = FlopController::new(nominal, *cost).map_err(RunError::SetUp)?;
                simulate_with(&truth, &mut c, self.x0, cost, &u_t, config, &extras)
                    .map_err(|f| RunError::Flop(f.error))?
            }
            Law::Nmpc => {
                let mut c =
                    Nmpc::new(nominal, *cost, nmpc_settings(cost)).map_err(RunError::SetUp)?;
                simulate_with(&truth, &mut c, self.x0, cost, &u_t, config, &extras)
                    .map_err(|f| RunError::Nmpc(f.error))?
            }
            Law::Energy => {
                let limit = config.u_max[0].min(-config.u_min[0]);
                let mut c = EnergySwingUp::for_plant(&self.model, self.pendulum, limit)
                    .map_err(RunError::SetUp)?;
                simulate_with(&truth, &mut c, self.x0, cost, &u_t, config, &extras)
                    .map_err(|f| RunError::Flop(f.error))?
            }
        })
    }

    /// Simulates the run and scores it.
    pub fn figures(&self) -> Result<(Trajectory<4, 1>, Figures), RunError> {
        let traj = self.simulate()?;
        let f = figures_of(&traj, &self.truth, self.pendulum, self.config.step);
        Ok((traj, f))
    }
}

/// The actuator time constant of a law's runs, in seconds: [`FLOP_LAG`] for FLOP and
/// NMPC, [`ENERGY_LAG`] for the energy method (thesis §2.8.2).
pub fn default_lag(law: Law) -> f64 {
    match law {
        Law::Flop | Law::Nmpc => FLOP_LAG,
        Law::Energy => ENERGY_LAG,
    }
}

/// Why a run of the study stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RunError {
    /// A controller could not be built.
    #[error("the controller could not be built: {0}")]
    SetUp(FlopError),
    /// The run of FLOP or of the energy method failed.
    #[error(transparent)]
    Flop(SimError<FlopError>),
    /// The run of the NMPC baseline failed.
    #[error(transparent)]
    Nmpc(SimError<NmpcError>),
}

/// The masses and length of `nominal` each scaled by an independent uniform factor in
/// [0.9, 1.1].
pub fn perturbed(nominal: &CartPoleParams, rng: &mut ChaCha8Rng) -> CartPoleParams {
    let nominal = *nominal;
    let mut factor = || rng.gen_range(0.9..=1.1);
    CartPoleParams {
        m_cart: nominal.m_cart * factor(),
        m_pole: nominal.m_pole * factor(),
        l: nominal.l * factor(),
        ..nominal
    }
}

/// The figures of a swing-up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Figures {
    /// The first time from which the pendulum stays in the upright band (|θ| < 5°,
    /// |θ̇| < 0.5 rad/s, θ modulo a turn) for 2 s; `None` if it never does.
    pub time_to_upright: Option<f64>,
    /// Whether it is in the band for the last 2 s of the run.
    pub up_at_end: bool,
    /// max |x|, in metres.
    pub max_travel: f64,
    /// max |ẍ| in units of g (9.81 m/s²), from the true plant's dynamics.
    pub max_accel_g: f64,
    /// J(T) of the thesis's cost (eq 94 without the S term), on the true trajectory.
    pub cost: f64,
}

fn in_band(x: &SVector<f64, 4>) -> bool {
    wrap_angle(x[S.theta]).abs() < UPRIGHT_ANGLE && x[S.omega].abs() < UPRIGHT_RATE
}

/// The figures of a trajectory of the point-mass plant `truth` ([`figures_of`]).
pub fn figures(traj: &Trajectory<4, 1>, truth: &CartPoleParams, step: f64) -> Figures {
    figures_of(traj, truth, Pendulum::PointMass, step)
}

/// The figures of a trajectory of the plant `truth` with `pendulum`.
pub fn figures_of(
    traj: &Trajectory<4, 1>,
    truth: &CartPoleParams,
    pendulum: Pendulum,
    step: f64,
) -> Figures {
    let hold = (UPRIGHT_HOLD / step).round() as usize;
    let n = traj.x.len();
    // run[k]: length of the in-band streak starting at k.
    let mut streak = vec![0usize; n + 1];
    for k in (0..n).rev() {
        streak[k] = if in_band(&traj.x[k]) {
            streak[k + 1] + 1
        } else {
            0
        };
    }
    let time_to_upright = (0..n).find(|&k| streak[k] >= hold).map(|k| traj.t[k]);
    let up_at_end = n >= hold && streak[n - hold] >= hold;
    let max_travel = traj.x.iter().map(|x| x[S.x].abs()).fold(0.0, f64::max);
    let max_accel_g = traj
        .x
        .iter()
        .zip(&traj.u)
        .map(|(x, u)| pendulum.dynamics(truth, x, u)[2].abs())
        .fold(0.0, f64::max)
        / 9.81;
    Figures {
        time_to_upright,
        up_at_end,
        max_travel,
        max_accel_g,
        cost: traj.final_cost(),
    }
}

/// The ranges of the campaign's random initial states (uniform in each).
pub const CAMPAIGN_RANGES: [(f64, f64); 4] = [(-0.5, 0.5), (-PI, PI), (-0.5, 0.5), (-2.0, 2.0)];

/// The run `index` of the campaign with `seed`: `template` with the initial state
/// [x, θ, ẋ, θ̇] uniform in [`CAMPAIGN_RANGES`] and the masses and length off by ±10 %,
/// from a generator seeded by (seed, index), so each run is reproducible alone and in
/// any order.
pub fn campaign_run(template: &Run, seed: u64, index: u64) -> Run {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    let x0 = SVector::from_fn(|i, _| {
        let (lo, hi) = CAMPAIGN_RANGES[i];
        rng.gen_range(lo..=hi)
    });
    Run {
        x0,
        truth: perturbed(&template.model, &mut rng),
        ..template.clone()
    }
}

/// The outcome of one campaign run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CampaignOutcome {
    /// The run finished; its figures.
    Finished(Figures),
    /// The simulation stopped with an error (a non-finite state or a singular law).
    Failed,
}

impl CampaignOutcome {
    /// The success criterion: in the upright band for the last 2 s of the run.
    pub fn success(&self) -> bool {
        matches!(self, CampaignOutcome::Finished(f) if f.up_at_end)
    }
}

/// The old name of [`CampaignOutcome`].
#[deprecated(since = "0.1.0", note = "renamed `CampaignOutcome`")]
pub type Outcome = CampaignOutcome;

/// Runs and scores campaign run `index` (see [`campaign_run`]).
pub fn campaign_outcome(template: &Run, seed: u64, index: u64) -> CampaignOutcome {
    match campaign_run(template, seed, index).figures() {
        Ok((_, f)) => CampaignOutcome::Finished(f),
        Err(_) => CampaignOutcome::Failed,
    }
}

/// The angle whose first crossing ends the pumping phase of a swing-up and starts its
/// catch: |θ| < 30° (θ modulo a turn), the energy method's switch ε.
pub const CATCH_ANGLE: f64 = SWITCH_ANGLE;

/// The cart's travel and acceleration in the two phases of a swing-up, split at the
/// first time |θ| < [`CATCH_ANGLE`]: the pumping phase before it, the catch from it on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhaseFigures {
    /// The first time |θ| < [`CATCH_ANGLE`], in seconds; `None` if the pendulum never
    /// gets there (the whole run is then the pumping phase).
    pub catch_start: Option<f64>,
    /// max |x| before the split, in metres.
    pub pump_travel: f64,
    /// max |ẍ| before the split, in units of g.
    pub pump_accel_g: f64,
    /// max |x| from the split on, in metres (0 without a catch).
    pub catch_travel: f64,
    /// max |ẍ| from the split on, in units of g (0 without a catch).
    pub catch_accel_g: f64,
}

/// The [`PhaseFigures`] of a trajectory of the plant `truth` with `pendulum`.
pub fn phase_figures(
    traj: &Trajectory<4, 1>,
    truth: &CartPoleParams,
    pendulum: Pendulum,
) -> PhaseFigures {
    let split = traj
        .x
        .iter()
        .position(|x| wrap_angle(x[S.theta]).abs() < CATCH_ANGLE)
        .unwrap_or(traj.x.len());
    let peaks = |range: std::ops::Range<usize>| {
        range.fold((0.0f64, 0.0f64), |(travel, accel), k| {
            let a = pendulum.dynamics(truth, &traj.x[k], &traj.u[k])[2].abs() / 9.81;
            (travel.max(traj.x[k][0].abs()), accel.max(a))
        })
    };
    let (pump_travel, pump_accel_g) = peaks(0..split);
    let (catch_travel, catch_accel_g) = peaks(split..traj.x.len());
    PhaseFigures {
        catch_start: traj.t.get(split).copied(),
        pump_travel,
        pump_accel_g,
        catch_travel,
        catch_accel_g,
    }
}

/// The largest real part of the eigenvalues of FLOP's closed loop (the S-weighted law
/// of `cost`) linearised at the upright, on the plant `model` with `pendulum`, with the
/// actuator lag 1/(1 + τ s) of time constant `lag` (s) in the loop: five states, the
/// plant's four and the applied force (four when `lag` is 0). By central differences
/// of step 1e-6; the zero-order hold of the control period and the force limit are
/// left out. Negative: the upright is stable.
pub fn upright_growth_rate(
    model: &CartPoleParams,
    pendulum: Pendulum,
    cost: &CostSpec<4, 1>,
    lag: f64,
) -> Result<f64, FlopError> {
    match pendulum {
        Pendulum::PointMass => growth_rate_on(CartPole::new(*model), cost, lag),
        Pendulum::Rod => growth_rate_on(CartPoleRod::new(rod_params(model)), cost, lag),
    }
}

fn growth_rate_on<P: Plant<4, 1> + Clone>(
    plant: P,
    cost: &CostSpec<4, 1>,
    lag: f64,
) -> Result<f64, FlopError> {
    let mut c = FlopController::new(plant.clone(), *cost)?;
    let h = 1e-6;
    let mut rates = |z: &SVector<f64, 5>| -> Result<SVector<f64, 5>, FlopError> {
        let x = SVector::from([z[0], z[1], z[2], z[3]]);
        let command = c.control(&x)?;
        if lag > 0.0 {
            let f = plant.dynamics(&x, &SVector::from([z[4]]));
            Ok(SVector::from([
                f[0],
                f[1],
                f[2],
                f[3],
                (command[0] - z[4]) / lag,
            ]))
        } else {
            let f = plant.dynamics(&x, &command);
            Ok(SVector::from([f[0], f[1], f[2], f[3], 0.0]))
        }
    };
    let n = if lag > 0.0 { 5 } else { 4 };
    let mut j = nalgebra::DMatrix::<f64>::zeros(n, n);
    for k in 0..n {
        let mut dz = SVector::<f64, 5>::zeros();
        dz[k] = h;
        let column = (rates(&dz)? - rates(&-dz)?) / (2.0 * h);
        for i in 0..n {
            j[(i, k)] = column[i];
        }
    }
    if j.iter().any(|v| !v.is_finite()) {
        return Err(FlopError::NonFiniteOutput);
    }
    Ok(j.complex_eigenvalues()
        .iter()
        .map(|e| e.re)
        .fold(f64::NEG_INFINITY, f64::max))
}
