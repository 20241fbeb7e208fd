//! A controller with a supervisor: a closure run before every step that may change
//! the controller while it runs (move an obstacle's parameters as a sensor reports
//! it, re-target, switch a cost), so that the simulator sees one controller.

use nalgebra::SVector;

use crate::controller::Controller;

/// `inner`, with `supervise(t, x, &mut inner)` called before each of its steps. An
/// error from the supervisor is the step's error.
///
/// # Example
/// ```
/// use flop_runtime::supervised::Supervised;
/// use flop_runtime::{plant, Controller, FlopController, Plant, SVector};
///
/// plant! {
///     /// A cart whose penalty keeps it from an obstacle at `x_obs`.
///     Cart {
///         params { x_obs: 5.0 }
///         state { p, v }
///         input { f }
///         dynamics { der(p) = v; der(v) = f; }
///         cost {
///             Q = diag(1.0, 1.0); R = diag(1.0); dtau = 0.5;
///             penalty = 10.0 * (-(p - x_obs).powi(2)).exp();
///         }
///     }
/// }
///
/// let flop = FlopController::new(Cart::default(), Cart::default_cost()).unwrap();
/// // The obstacle moves with t: a parameter only the penalty reads, so moving it
/// // costs nothing beyond the next step.
/// let mut moving = Supervised::new(flop, |t, _x, flop| {
///     flop.update_params(|p| p.x_obs = 5.0 - t)
/// });
/// let u = moving.control(2.0, &SVector::from([1.0, 0.0])).unwrap();
/// assert_eq!(moving.inner.params().x_obs, 3.0);
/// assert!(u[0].is_finite());
/// ```
#[derive(Clone, Debug)]
pub struct Supervised<C, F> {
    /// The controller supervised.
    pub inner: C,
    supervise: F,
}

impl<C, F> Supervised<C, F> {
    /// `inner` with the supervisor `supervise`. (The bounds are those of the
    /// [`Controller`] impl, stated here so that the closure's argument types are
    /// inferred.)
    pub fn new<const N: usize, const M: usize>(inner: C, supervise: F) -> Self
    where
        C: Controller<N, M>,
        F: FnMut(f64, &SVector<f64, N>, &mut C) -> Result<(), C::Error>,
    {
        Self { inner, supervise }
    }
}

impl<C, F, const N: usize, const M: usize> Controller<N, M> for Supervised<C, F>
where
    C: Controller<N, M>,
    F: FnMut(f64, &SVector<f64, N>, &mut C) -> Result<(), C::Error>,
{
    type Error = C::Error;

    fn control(&mut self, t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, C::Error> {
        (self.supervise)(t, x, &mut self.inner)?;
        self.inner.control(t, x)
    }

    fn phase(&self) -> usize {
        self.inner.phase()
    }

    fn penalty_terms(&self) -> &'static [&'static str] {
        self.inner.penalty_terms()
    }

    fn penalty_term_values(&self, x: &SVector<f64, N>, values: &mut [f64]) {
        self.inner.penalty_term_values(x, values)
    }

    fn input_limits(&self) -> Option<crate::controller::InputBox<M>> {
        self.inner.input_limits()
    }

    fn last_clip(&self) -> Option<SVector<f64, M>> {
        self.inner.last_clip()
    }

    fn current_cost(&self) -> Option<(crate::plant::CostSpec<N, M>, SVector<f64, M>)> {
        self.inner.current_cost()
    }

    fn estimate(&self) -> Option<crate::controller::Estimate<N>> {
        self.inner.estimate()
    }
}
