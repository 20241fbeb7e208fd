//! Offset-free control: the target follows the plant's disturbance states.
//!
//! A state declared `d: disturbance` ([`Plant::DISTURBANCE_STATES`]) is constant in the
//! model and found by an estimator (the [`Ekf`](crate::Ekf) of the same plant) from the
//! measurements. It is never an error for the law: before each step the target's
//! disturbance entries take the state's, so x − x_T is zero there and u_T is the input
//! that holds the target *under the estimated disturbance*. When the loop settles, the
//! filter's innovation is zero and the model's steady state is the target, so the
//! measured outputs reach theirs whatever constant model error the disturbance
//! absorbs (`docs/theory.md` §26).

use nalgebra::SVector;

use super::FlopController;
use crate::error::FlopError;
use crate::plant::Plant;

/// Whether any entry is set; `const`, so that a plant without disturbances compiles
/// the check away.
pub(super) const fn any(flags: &[bool]) -> bool {
    let mut i = 0;
    while i < flags.len() {
        if flags[i] {
            return true;
        }
        i += 1;
    }
    false
}

impl<P: Plant<N, M>, const N: usize, const M: usize> FlopController<P, N, M> {
    /// Moves the target's disturbance entries to `x`'s, re-making the operating point
    /// (u_T, B, the law's matrices) when one changed. `x` must be finite (a non-finite
    /// entry is the state's error, not the target's). A refused target (no input holds
    /// it under this disturbance) leaves the controller as it was.
    #[cold]
    #[inline(never)]
    pub(super) fn follow_disturbances(&mut self, x: &SVector<f64, N>) -> Result<(), FlopError> {
        if !crate::linalg::all_finite(x) {
            return Err(super::non_finite_state(x));
        }
        let mut target = self.cost.target;
        let mut moved = false;
        for i in 0..N {
            if P::DISTURBANCE_STATES[i] && target[i] != x[i] {
                target[i] = x[i];
                moved = true;
            }
        }
        if moved {
            self.retarget(target, self.reference)?;
        }
        Ok(())
    }
}
