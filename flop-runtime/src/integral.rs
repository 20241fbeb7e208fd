//! Integral action: the target of some states shifted by the integral of their error,
//! the simpler alternative to disturbance states (`docs/theory.md` §26).
//!
//! [`Integral`] keeps the user's target x_T and, for the chosen states s, a shift z
//! that grows with their error, ż_s = (x_T,s − x_s) / T_i; the controller aims at
//! x_T + z. At rest ż = 0, so x_s = x_T,s whatever constant model error holds the
//! plant off its target, with no model of that error and no estimator. Its price: one
//! time constant T_i to choose (slower than the loop, or the two oscillate), a slower
//! recovery than a disturbance estimate's, and a shifted target that must still be an
//! equilibrium of the model. Integration pauses while an input sits at its limit
//! (conditional integration: the shift cannot wind up while the actuators cannot act
//! on it).

use nalgebra::SVector;

use crate::angles;
use crate::controller::{non_finite_state, Controller, FlopController};
use crate::error::FlopError;
use crate::linalg;
use crate::plant::Plant;

/// A FLOP controller with integral action on some of its states; see the module doc.
#[derive(Clone, Debug)]
pub struct Integral<P, const N: usize, const M: usize> {
    flop: FlopController<P, N, M>,
    /// The user's target.
    target: SVector<f64, N>,
    /// Which states are integrated.
    states: [bool; N],
    /// 1 / T_i.
    rate: f64,
    /// z: the controller aims at `target + shift`.
    shift: SVector<f64, N>,
    /// The last step's time.
    last: Option<f64>,
}

impl<P: Plant<N, M>, const N: usize, const M: usize> Integral<P, N, M> {
    /// `flop` with integral action on `states`, of time constant `time_constant` (s,
    /// finite and > 0); the target is `flop`'s. A state that is a disturbance
    /// ([`Plant::DISTURBANCE_STATES`]) cannot be integrated: its target follows the
    /// estimate already.
    pub fn new(
        flop: FlopController<P, N, M>,
        states: [bool; N],
        time_constant: f64,
    ) -> Result<Self, FlopError> {
        crate::validate::check_scalar(
            time_constant,
            "the integral's time constant",
            "it must be finite and > 0, with a finite reciprocal",
            |t| t > 0.0 && (1.0 / t).is_finite(),
        )?;
        if let Some(index) = (0..N).find(|&i| states[i] && P::DISTURBANCE_STATES[i]) {
            return Err(FlopError::SettingOutOfRange {
                what: "an integrated state",
                value: index as f64,
                allowed: "a state that is not a disturbance (its target follows the estimate)",
            });
        }
        Ok(Self {
            target: flop.cost().target,
            flop,
            states,
            rate: 1.0 / time_constant,
            shift: SVector::zeros(),
            last: None,
        })
    }

    /// A new target; the shift, which holds what the integral has learnt of the model's
    /// error, is kept.
    pub fn set_target(&mut self, target: SVector<f64, N>) -> Result<(), FlopError> {
        self.flop.set_target(target + self.shift)?;
        self.target = target;
        Ok(())
    }

    /// The user's target (the controller aims at it plus [`Integral::shift`]).
    pub fn target(&self) -> &SVector<f64, N> {
        &self.target
    }

    /// z, the shift of the target the integral has built up.
    pub fn shift(&self) -> &SVector<f64, N> {
        &self.shift
    }

    /// Forgets the shift and the last step's time.
    pub fn reset(&mut self) -> Result<(), FlopError> {
        self.flop.set_target(self.target)?;
        self.shift = SVector::zeros();
        self.last = None;
        Ok(())
    }

    /// The controller, aiming at the shifted target.
    pub fn inner(&self) -> &FlopController<P, N, M> {
        &self.flop
    }

    /// Whether the limits changed the last input (the law asked for more than the
    /// actuators give).
    fn saturated(&self) -> bool {
        self.flop.last_clip().is_some()
    }
}

impl<P: Plant<N, M>, const N: usize, const M: usize> Controller<N, M> for Integral<P, N, M> {
    type Error = FlopError;

    /// Integrates the error since the last step (not while an input sat at its limit),
    /// aims the controller at the shifted target, and steps it. A refused step (a
    /// non-finite state, a shifted target no input holds) changes nothing.
    fn control(&mut self, t: f64, x: &SVector<f64, N>) -> Result<SVector<f64, M>, FlopError> {
        if !linalg::all_finite(x) {
            return Err(non_finite_state(x));
        }
        let mut shift = self.shift;
        if let Some(last) = self.last {
            let dt = t - last;
            if dt > 0.0 && !self.saturated() {
                let error = angles::state_error(x, &self.target, &P::ANGLE_STATES);
                for i in 0..N {
                    if self.states[i] {
                        shift[i] -= self.rate * dt * error[i];
                    }
                }
            }
        }
        if shift != self.shift {
            self.flop.set_target(self.target + shift)?;
        }
        let u = self.flop.control(x)?;
        self.shift = shift;
        self.last = Some(t);
        Ok(u)
    }

    fn phase(&self) -> usize {
        self.flop.phase()
    }

    fn penalty_terms(&self) -> &'static [&'static str] {
        self.flop.penalty_terms()
    }

    fn penalty_term_values(&self, x: &SVector<f64, N>, values: &mut [f64]) {
        self.flop.penalty_term_values(x, values)
    }

    fn input_limits(&self) -> Option<crate::controller::InputBox<M>> {
        self.flop.input_limits()
    }

    fn last_clip(&self) -> Option<SVector<f64, M>> {
        self.flop.last_clip()
    }

    fn current_cost(&self) -> Option<(crate::plant::CostSpec<N, M>, SVector<f64, M>)> {
        // Scored against the user's target, not the shifted one the law aims at.
        let (mut cost, input) = Controller::current_cost(&self.flop)?;
        cost.target = self.target;
        Some((cost, input))
    }
}
