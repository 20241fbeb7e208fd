//! Nonlinear model predictive control: the baseline whose cost FLOP is meant to avoid.
//!
//! At every call, [`Nmpc`] minimises the cost of the plant's next `intervals` control
//! intervals over the inputs it holds in each, from the measured state, and applies the
//! first. The method is single shooting:
//!
//! - the inputs are the only unknowns; each interval integrates the plant with
//!   `substeps` explicit Euler steps, the input held;
//! - the objective is FLOP's own cost integrated along that prediction,
//!   J = Σ δ [½ eᵀQe + g(x) + ½ (u − u_T)ᵀR(u − u_T) + g(u)] + ½ e_Tᵀ P e_T with
//!   e = x − x_T, δ the Euler step and P the terminal weight, so that the two methods
//!   are asked the same question;
//! - its gradient is exact, by the adjoint (backward) recursion of the discretised
//!   dynamics, from the generated Jacobians ([`Plant::fused_relinearised`]):
//!   λ_T = P e_T, λ_j = δ (Q e_j + γ(x_j)) + (I + δ Φ̃_j)ᵀ λ_{j+1}, and
//!   ∂J/∂u_k = Σ_j∈k δ [R (u_k − u_T) + ∇g(u_k) + h(x_j)ᵀ λ_{j+1}], h(x) the input
//!   matrix;
//! - input bounds are kept by a change of variables, u = c + r tanh(v), with c the
//!   middle of the bounds and r their half-width, so the minimisation is unconstrained;
//! - the minimiser is argmin's L-BFGS with the Moré-Thuente line search, warm-started
//!   from the previous call's plan shifted by one interval (the controller assumes it is
//!   called once per interval, as a sampled controller is).
//!
//! This is the textbook NMPC, not a tuned one: a real-time implementation (acados'
//! SQP-RTI, say) would use multiple shooting, a Gauss-Newton Hessian and a structured
//! QP solver. [`NmpcReport`] counts the objective evaluations, so that the cost of the
//! model and its derivatives alone, the part no implementation avoids, can be told from
//! the optimiser's own overhead (`docs/performance.md`).

use std::cell::{Cell, RefCell};

use argmin::core::{
    CostFunction, Error as ArgminError, Executor, Gradient, TerminationReason, TerminationStatus,
};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
use nalgebra::{SMatrix, SVector};

use crate::controller::Controller;
use crate::error::FlopError;
use crate::plant::{CostSpec, Plant};

/// The largest |v| a bounded input's variable keeps between calls (tanh 3 = 0.995).
pub const FREE_LIMIT: f64 = 3.0;

/// How [`Nmpc`] predicts and how hard it optimises.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NmpcSettings<const N: usize, const M: usize> {
    /// Number of control intervals in the prediction (1 to [`MAX_INTERVALS`]).
    pub intervals: usize,
    /// Length of one interval in seconds: the control period.
    pub interval: f64,
    /// Explicit Euler steps per interval (≥ 1).
    pub substeps: usize,
    /// P, the weight of the final state's error ½ e_Tᵀ P e_T (symmetric, ⪰ 0).
    pub terminal: SMatrix<f64, N, N>,
    /// Lower input bounds (−inf for none; an input is bounded on both sides or not at
    /// all).
    pub input_lower: SVector<f64, M>,
    /// Upper input bounds (+inf for none).
    pub input_upper: SVector<f64, M>,
    /// L-BFGS iterations per call at most (≥ 1): a small number makes a real-time
    /// iteration scheme of it.
    pub max_iterations: u64,
    /// Stop when ‖∇J‖ falls below this.
    pub gradient_tolerance: f64,
    /// L-BFGS memory (≥ 1).
    pub memory: usize,
}

/// The most intervals an NMPC plans over ([`NmpcSettings::intervals`]).
pub const MAX_INTERVALS: usize = 100_000;
/// The most Euler steps per interval ([`NmpcSettings::substeps`]).
pub const MAX_INTERVAL_SUBSTEPS: usize = 1_000;
/// The largest L-BFGS memory ([`NmpcSettings::memory`]).
pub const MAX_MEMORY: usize = 1_000;

impl<const N: usize, const M: usize> NmpcSettings<N, M> {
    /// `intervals` intervals of `interval` seconds, one Euler step each, the terminal
    /// weight Q of `cost`, no input bounds, at most 50 iterations to ‖∇J‖ < 1e-6, memory 7.
    pub fn new(intervals: usize, interval: f64, cost: &CostSpec<N, M>) -> Self {
        Self {
            intervals,
            interval,
            substeps: 1,
            terminal: cost.q,
            input_lower: SVector::repeat(f64::NEG_INFINITY),
            input_upper: SVector::repeat(f64::INFINITY),
            max_iterations: 50,
            gradient_tolerance: 1e-6,
            memory: 7,
        }
    }

    /// The middle c and half-width r of input `i`'s bounds, `None` when it is unbounded
    /// (u = c + r tanh v, or u = v).
    fn bounds(&self, i: usize) -> Option<(f64, f64)> {
        let (lo, hi) = (self.input_lower[i], self.input_upper[i]);
        lo.is_finite().then(|| ((hi + lo) / 2.0, (hi - lo) / 2.0))
    }

    fn check(&self) -> Result<(), FlopError> {
        let bad = |what| Err(FlopError::NonFiniteSetting { what });
        for (what, zero) in [
            ("the NMPC's intervals", self.intervals == 0),
            ("the NMPC's substeps", self.substeps == 0),
            ("the NMPC's memory", self.memory == 0),
            ("the NMPC's iterations", self.max_iterations == 0),
        ] {
            if zero {
                return Err(FlopError::SettingOutOfRange {
                    what,
                    value: 0.0,
                    allowed: "it must be at least 1",
                });
            }
        }
        // Each call plans intervals × M inputs and integrates intervals × substeps steps,
        // per L-BFGS iteration, with memory pairs of that size: bounded, so that a
        // controller cannot ask for a plan no machine holds.
        for (what, value, max, allowed) in [
            (
                "the NMPC's intervals",
                self.intervals,
                MAX_INTERVALS,
                "it must be at most 100,000",
            ),
            (
                "the NMPC's substeps",
                self.substeps,
                MAX_INTERVAL_SUBSTEPS,
                "it must be at most 1,000",
            ),
            (
                "the NMPC's memory",
                self.memory,
                MAX_MEMORY,
                "it must be at most 1,000",
            ),
        ] {
            if value > max {
                return Err(FlopError::SettingOutOfRange {
                    what,
                    value: value as f64,
                    allowed,
                });
            }
        }
        crate::validate::check_scalar(
            self.interval,
            "the NMPC's interval",
            "it must be > 0",
            |v| v > 0.0,
        )?;
        if self.gradient_tolerance.is_nan() {
            return bad("the NMPC's gradient tolerance");
        }
        if !(self.gradient_tolerance >= 0.0) {
            return Err(FlopError::SettingOutOfRange {
                what: "the NMPC's gradient tolerance",
                value: self.gradient_tolerance,
                allowed: "it must be ≥ 0",
            });
        }
        if !self.terminal.iter().all(|v| v.is_finite()) {
            return bad("the NMPC's terminal weight");
        }
        // λ_T = P e_T is the gradient of ½ eᵀPe only for a symmetric P.
        let asymmetry = (self.terminal - self.terminal.transpose()).amax();
        if asymmetry > 1e-12 * self.terminal.amax() {
            return Err(FlopError::NotSymmetric {
                matrix: "the NMPC's terminal weight P",
                asymmetry,
            });
        }
        for i in 0..M {
            let (lo, hi) = (self.input_lower[i], self.input_upper[i]);
            let unbounded = lo == f64::NEG_INFINITY && hi == f64::INFINITY;
            let bounded = lo.is_finite() && hi.is_finite() && lo < hi;
            if !(unbounded || bounded) {
                return Err(FlopError::InvalidInputLimits {
                    index: i,
                    lower: lo,
                    upper: hi,
                });
            }
        }
        Ok(())
    }
}

/// What the last [`Nmpc::control`] call did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NmpcReport {
    /// L-BFGS iterations taken.
    pub iterations: u64,
    /// Evaluations of the objective alone (one prediction each).
    pub cost_evaluations: usize,
    /// Evaluations of the objective's gradient (one prediction and one adjoint sweep
    /// each; a gradient asked for twice at one point is computed once).
    pub gradient_evaluations: usize,
    /// Whether ‖∇J‖ reached the tolerance (else the iteration budget ran out, or the
    /// minimiser stopped).
    pub converged: bool,
    /// Whether the minimiser stopped on an error: a line search that found no
    /// decrease, or a trial prediction that overflowed. The best plan it had found is
    /// then applied, or the previous plan, shifted, if it had found none.
    pub failed: bool,
    /// J of the plan applied.
    pub cost: f64,
}

/// The single-shooting NMPC controller (see the module documentation).
#[derive(Clone, Debug)]
pub struct Nmpc<P, const N: usize, const M: usize> {
    plant: P,
    cost: CostSpec<N, M>,
    settings: NmpcSettings<N, M>,
    u_target: SVector<f64, M>,
    /// The unconstrained variables v of every interval, interval-major.
    plan: Vec<f64>,
    report: Option<NmpcReport>,
}

impl<P: Plant<N, M>, const N: usize, const M: usize> Nmpc<P, N, M> {
    /// An NMPC for `plant` with FLOP's `cost` (its target, Q, R and the plant's
    /// penalties; Δτ and S are not used). The target must be an equilibrium, as for
    /// [`crate::FlopController::new`]; the initial plan holds u_T.
    pub fn new(
        plant: P,
        cost: CostSpec<N, M>,
        settings: NmpcSettings<N, M>,
    ) -> Result<Self, FlopError> {
        crate::validate::check_cost(&cost)?;
        settings.check()?;
        let u_target = crate::equilibrium::target_input(&plant, &cost.target)?.input;
        let mut nmpc = Self {
            plant,
            cost,
            settings,
            u_target,
            plan: Vec::new(),
            report: None,
        };
        nmpc.reset();
        Ok(nmpc)
    }

    /// The settings.
    pub fn settings(&self) -> &NmpcSettings<N, M> {
        &self.settings
    }

    /// u_T, the input that holds the target.
    pub fn target_input(&self) -> &SVector<f64, M> {
        &self.u_target
    }

    /// What the last call did (`None` before the first).
    pub fn last_report(&self) -> Option<NmpcReport> {
        self.report
    }

    /// Forgets the plan: the next call starts from u_T on every interval.
    pub fn reset(&mut self) {
        let v = self.to_free(&self.u_target);
        self.plan = (0..self.settings.intervals)
            .flat_map(|_| v.iter().copied())
            .collect();
        // A u_T on a bound maps to |v| ≈ 10, where the gradient vanishes.
        self.unsaturate_plan();
        self.report = None;
    }

    /// The inputs of the current plan, one per interval: after a call, the plan that
    /// call found, with its bounded variables pulled back to |v| ≤ [`FREE_LIMIT`] (so
    /// that its first input may differ from the one returned by up to 0.5 % of the
    /// bounds' half-width).
    pub fn planned_inputs(&self) -> Vec<SVector<f64, M>> {
        self.plan
            .chunks(M)
            .map(|v| self.shooting(&SVector::zeros()).input(v))
            .collect()
    }

    /// J and ∂J/∂v of the prediction from `x0` with the unconstrained variables `v`
    /// (interval-major, `intervals × M` of them; u = v for unbounded inputs): what the
    /// minimiser sees, public so that its gradient can be checked.
    pub fn objective(&self, x0: &SVector<f64, N>, v: &[f64]) -> (f64, Vec<f64>) {
        let s = self.shooting(x0);
        (s.value(v), s.gradient_of(v))
    }

    fn shooting(&self, x0: &SVector<f64, N>) -> Shooting<'_, P, N, M> {
        Shooting {
            plant: &self.plant,
            cost: &self.cost,
            settings: &self.settings,
            u_target: self.u_target,
            x0: *x0,
            cost_evaluations: Cell::new(0),
            gradient_evaluations: Cell::new(0),
            last_gradient: RefCell::new(None),
        }
    }

    /// v of an input: the inverse of u = c + r tanh(v), an input at or past a bound
    /// taken just inside it.
    fn to_free(&self, u: &SVector<f64, M>) -> SVector<f64, M> {
        SVector::from_fn(|i, _| match self.settings.bounds(i) {
            Some((c, r)) => ((u[i] - c) / r).clamp(-1.0 + 1e-9, 1.0 - 1e-9).atanh(),
            None => u[i],
        })
    }

    /// Pulls the plan's bounded variables back to |v| ≤ [`FREE_LIMIT`]. Deep in
    /// saturation, du/dv = r (1 − tanh² v) vanishes and with it the gradient: a plan
    /// left there would look converged to the next call whatever the state. At the
    /// limit the input is within 0.5 % of its bound.
    fn unsaturate_plan(&mut self) {
        for (k, v) in self.plan.iter_mut().enumerate() {
            if self.settings.bounds(k % M).is_some() {
                *v = v.clamp(-FREE_LIMIT, FREE_LIMIT);
            }
        }
    }

    /// The NMPC input at `x`: minimises J over the plan, warm-started from the last one
    /// shifted by one interval, and returns the plan's first input.
    pub fn control(&mut self, x: &SVector<f64, N>) -> Result<SVector<f64, M>, NmpcError> {
        if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(NmpcError::NonFiniteState { index, value });
        }
        // The warm start: what the last call planned for the intervals after its first.
        if self.report.is_some() && self.plan.len() > M {
            self.plan.rotate_left(M);
            let n = self.plan.len();
            let (head, tail) = self.plan.split_at_mut(n - M);
            tail.copy_from_slice(&head[n - 2 * M..]);
        }
        let start = self.plan.clone();
        let problem = self.shooting(x);
        let solver = LBFGS::new(MoreThuenteLineSearch::new(), self.settings.memory)
            .with_tolerance_grad(self.settings.gradient_tolerance)
            .and_then(|s| s.with_tolerance_cost(0.0));
        let outcome = solver.and_then(|solver| {
            Executor::new(&problem, solver)
                .configure(|state| {
                    state
                        .param(start.clone())
                        .max_iters(self.settings.max_iterations)
                })
                .run()
        });
        let (plan, iterations, converged, failed) = match outcome {
            Ok(result) => {
                let state = result.state();
                let converged = matches!(
                    state.termination_status,
                    TerminationStatus::Terminated(TerminationReason::SolverConverged)
                );
                // argmin ends a run whose line search failed with `SolverExit`, keeping
                // the best point so far.
                let stopped = matches!(
                    state.termination_status,
                    TerminationStatus::Terminated(TerminationReason::SolverExit(_))
                );
                match state.best_param.clone() {
                    Some(best) if best.iter().all(|v| v.is_finite()) => {
                        (best, state.iter, converged, stopped)
                    }
                    _ => (start, state.iter, false, true),
                }
            }
            Err(_) => (start, 0, false, true),
        };
        let cost = problem.value(&plan);
        let u = problem.input(&plan[..M]);
        self.report = Some(NmpcReport {
            iterations,
            cost_evaluations: problem.cost_evaluations.get(),
            gradient_evaluations: problem.gradient_evaluations.get(),
            converged,
            failed,
            cost,
        });
        self.plan = plan;
        self.unsaturate_plan();
        if u.iter().all(|v| v.is_finite()) {
            Ok(u)
        } else {
            Err(NmpcError::NonFiniteInput)
        }
    }
}

/// Why an [`Nmpc`] step gave no input.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum NmpcError {
    /// A state component is NaN or infinite.
    #[error("state component {index} is not finite ({value})")]
    NonFiniteState {
        /// Which component.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// Every plan the minimiser tried, the previous one included, gave a non-finite
    /// first input. A guard: a non-finite best plan is replaced by the warm start, and
    /// the inputs are finite functions of a finite plan, so no input known today
    /// reaches it (no test produces it).
    #[error("the NMPC's plan gave a non-finite input")]
    NonFiniteInput,
}

impl<P: Plant<N, M>, const N: usize, const M: usize> Controller<N, M> for Nmpc<P, N, M> {
    type Error = NmpcError;

    fn control(&mut self, _t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, NmpcError> {
        Nmpc::control(self, x)
    }

    fn penalty_terms(&self) -> &'static [&'static str] {
        P::PENALTY_TERMS
    }

    fn penalty_term_values(&self, x: &SVector<f64, N>, values: &mut [f64]) {
        let x = crate::angles::near_target(x, &self.cost.target, &P::ANGLE_STATES);
        self.plant.penalty_term_values(&x, values);
    }
}

/// One minimisation's objective: the prediction from `x0`.
struct Shooting<'a, P, const N: usize, const M: usize> {
    plant: &'a P,
    cost: &'a CostSpec<N, M>,
    settings: &'a NmpcSettings<N, M>,
    u_target: SVector<f64, M>,
    x0: SVector<f64, N>,
    cost_evaluations: Cell<usize>,
    gradient_evaluations: Cell<usize>,
    /// The last gradient computed, and where. L-BFGS asks for the gradient at the
    /// point its line search accepted, which the line search has just evaluated there:
    /// without this, about 40 % of the gradients of a step were computed twice.
    last_gradient: RefCell<Option<(Vec<f64>, Vec<f64>)>>,
}

impl<P: Plant<N, M>, const N: usize, const M: usize> Shooting<'_, P, N, M> {
    fn step(&self) -> f64 {
        self.settings.interval / self.settings.substeps as f64
    }

    /// u = c + r tanh(v) for bounded inputs, v otherwise.
    fn input(&self, v: &[f64]) -> SVector<f64, M> {
        SVector::from_fn(|i, _| match self.settings.bounds(i) {
            Some((c, r)) => c + r * v[i].tanh(),
            None => v[i],
        })
    }

    /// du/dv, entry by entry.
    fn input_slope(&self, v: &[f64]) -> SVector<f64, M> {
        SVector::from_fn(|i, _| match self.settings.bounds(i) {
            Some((_, r)) => r * (1.0 - v[i].tanh().powi(2)),
            None => 1.0,
        })
    }

    /// The running cost's input part per unit time: ½ (u − u_T)ᵀR(u − u_T) + g(u).
    fn input_cost(&self, u: &SVector<f64, M>) -> f64 {
        let du = u - self.u_target;
        0.5 * du.dot(&(self.cost.r * du)) + self.plant.input_penalty(u)
    }

    /// The running cost's state part per unit time: ½ eᵀQe + g(x).
    fn state_cost(&self, x: &SVector<f64, N>) -> f64 {
        let e = x - self.cost.target;
        0.5 * e.dot(&(self.cost.q * e)) + self.plant.penalty(x)
    }

    fn terminal_cost(&self, x: &SVector<f64, N>) -> f64 {
        let e = x - self.cost.target;
        0.5 * e.dot(&(self.settings.terminal * e))
    }

    /// x with its angle states ([`Plant::ANGLE_STATES`]) within half a turn of the
    /// target, as the controllers measure them: the prediction keeps them there, so
    /// that the cost sees them as a measurement modulo a turn does. A swing-up needs
    /// it: with θ's cost θ² unwrapped, a prediction through the bottom is costed as
    /// winding away from the top.
    fn wrap(&self, x: SVector<f64, N>) -> SVector<f64, N> {
        crate::angles::near_target(&x, &self.cost.target, &P::ANGLE_STATES)
    }

    /// J(v), by one prediction.
    fn value(&self, v: &[f64]) -> f64 {
        self.cost_evaluations.set(self.cost_evaluations.get() + 1);
        let h = self.step();
        let mut x = self.wrap(self.x0);
        let mut total = 0.0;
        for vk in v.chunks(M) {
            let u = self.input(vk);
            let input_cost = self.input_cost(&u);
            for _ in 0..self.settings.substeps {
                total += h * (self.state_cost(&x) + input_cost);
                x = self.wrap(x + h * self.plant.dynamics(&x, &u));
            }
        }
        total + self.terminal_cost(&x)
    }

    /// ∂J/∂v, by one prediction and the adjoint sweep back along it.
    fn gradient_of(&self, v: &[f64]) -> Vec<f64> {
        self.gradient_evaluations
            .set(self.gradient_evaluations.get() + 1);
        let (h, substeps) = (self.step(), self.settings.substeps);
        // Forward: the states and, at each, Φ̃ = ∂f/∂x, h(x) and γ.
        let mut states = Vec::with_capacity(v.len() / M * substeps + 1);
        let mut evals = Vec::with_capacity(v.len() / M * substeps);
        // Wrapping an angle has derivative 1: the recursion is the same.
        let mut x = self.wrap(self.x0);
        let offset = self.plant.offset();
        for vk in v.chunks(M) {
            let u = self.input(vk);
            for _ in 0..substeps {
                let e = self.plant.fused_relinearised(&x, &u);
                states.push(x);
                x = self.wrap(x + h * (e.drift + e.input_matrix * u + offset));
                evals.push(e);
            }
        }
        // Backward.
        let mut lambda: SVector<f64, N> = self.settings.terminal * (x - self.cost.target);
        let mut grad = vec![0.0; v.len()];
        for (k, vk) in v.chunks(M).enumerate().rev() {
            let u = self.input(vk);
            let mut du = SVector::<f64, M>::zeros();
            let input_rate =
                self.cost.r * (u - self.u_target) + self.plant.input_penalty_gradient(&u);
            for j in (k * substeps..(k + 1) * substeps).rev() {
                let (xj, e) = (&states[j], &evals[j]);
                du += h * (input_rate + e.input_matrix.transpose() * lambda);
                let rate = self.cost.q * (xj - self.cost.target) + e.penalty_gradient;
                lambda = h * rate + lambda + h * (e.phi_jacobian.transpose() * lambda);
            }
            let slope = self.input_slope(vk);
            for i in 0..M {
                grad[k * M + i] = du[i] * slope[i];
            }
        }
        grad
    }
}

impl<P: Plant<N, M>, const N: usize, const M: usize> CostFunction for &Shooting<'_, P, N, M> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, v: &Self::Param) -> Result<f64, ArgminError> {
        let j = self.value(v);
        if j.is_finite() {
            Ok(j)
        } else {
            Err(ArgminError::msg("the prediction overflowed"))
        }
    }
}

impl<P: Plant<N, M>, const N: usize, const M: usize> Gradient for &Shooting<'_, P, N, M> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;

    fn gradient(&self, v: &Self::Param) -> Result<Vec<f64>, ArgminError> {
        if let Some((at, gradient)) = &*self.last_gradient.borrow() {
            if at == v {
                return Ok(gradient.clone());
            }
        }
        let gradient = self.gradient_of(v);
        *self.last_gradient.borrow_mut() = Some((v.clone(), gradient.clone()));
        Ok(gradient)
    }
}
