//! What the limits took from a step: the law's push split by what makes it (the
//! target error and each penalty term), and the part the limits cut most.
//!
//! Eq 84 is linear in its right-hand side: λ = (Φ̃ᵀ + G)⁻¹ (Q (x − x_T) + Σ_k γ_k), so
//! the push u − u_T = R⁻¹Bᵀλ is the sum of one push per part. The per-term gradients
//! γ_k are central differences of the plant's `penalty_term_values` (the generated
//! code emits the sum's gradient, γ, exactly, and the terms' values; a per-term
//! gradient is needed only here, when a user asks why an input was cut): accurate to
//! about 1e-6 of each part, far below what naming the largest needs.

use std::string::String;
use std::vec::Vec;

use nalgebra::SVector;

use super::setup::Law;
use super::FlopController;
use crate::angles;
use crate::error::FlopError;
use crate::plant::Plant;

/// A step's push, split; see the module doc.
#[derive(Clone, Debug, PartialEq)]
pub struct Push<const M: usize> {
    /// The input the law asks for, before the limits.
    pub asked: SVector<f64, M>,
    /// The input it gives, within the limits (by the controller's
    /// [`Saturation`](super::Saturation)).
    pub given: SVector<f64, M>,
    /// u_T, which the push is measured from.
    pub reference: SVector<f64, M>,
    /// Each part of the push asked − u_T and what makes it: `"Q (x − x_T)"` for the
    /// target error, then each named penalty term (or `"g(x)"` for a plant whose
    /// penalty has no named terms). They sum to asked − u_T.
    pub parts: Vec<(String, SVector<f64, M>)>,
}

impl<const M: usize> Push<M> {
    /// Whether the limits changed the input.
    pub fn clipped(&self) -> bool {
        self.asked != self.given
    }

    /// The part whose push the limits cut most, and how much of the cut its push
    /// covers (its push projected on the cut, asked − given, over the cut's length:
    /// 1 when the cut takes exactly what that part asked along it). `None` when
    /// nothing was cut.
    pub fn most_clipped(&self) -> Option<(&str, f64)> {
        let cut = self.asked - self.given;
        let length = cut.norm();
        if length == 0.0 {
            return None;
        }
        self.parts
            .iter()
            .map(|(name, push)| (name.as_str(), push.dot(&cut) / (length * length)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }
}

impl<P: Plant<N, M>, const N: usize, const M: usize> FlopController<P, N, M> {
    /// The push of eq 84 at `x`, split by what makes it, and what the limits make of
    /// it (the controller is not changed). Only for eq 84: the other laws are not
    /// linear in their right-hand side (`UnsupportedCost`).
    pub fn push_at(&self, x: &SVector<f64, N>) -> Result<Push<M>, FlopError> {
        if !matches!(self.point.law, Law::Plain) {
            return Err(FlopError::UnsupportedCost {
                law: "split of the push (FlopController::push_at)",
                term: "a law other than eq 84 (an S or an input penalty)",
                hint: "split the push of an eq 84 controller with the same target and weights",
            });
        }
        let x = self.measured(x)?;
        let lin = self.linearised(&x);
        let error = x - self.cost.target;
        let mut rhs_parts: Vec<(String, SVector<f64, N>)> =
            vec![("Q (x − x_T)".into(), self.cost.q * error)];
        let names = P::PENALTY_TERMS;
        if names.is_empty() {
            rhs_parts.push(("g(x)".into(), lin.eval.penalty_gradient));
        } else {
            let mut gradients = vec![SVector::<f64, N>::zeros(); names.len()];
            let (mut up, mut down) = (vec![0.0; names.len()], vec![0.0; names.len()]);
            for j in 0..N {
                let h = 1e-6 * x[j].abs().max(1.0);
                let (mut xu, mut xd) = (x, x);
                xu[j] += h;
                xd[j] -= h;
                // Evaluated where the law evaluates (angles near the target).
                let xu = angles::near_target(&xu, &self.cost.target, &P::ANGLE_STATES);
                let xd = angles::near_target(&xd, &self.cost.target, &P::ANGLE_STATES);
                self.plant.penalty_term_values(&xu, &mut up);
                self.plant.penalty_term_values(&xd, &mut down);
                for k in 0..names.len() {
                    gradients[k][j] = (up[k] - down[k]) / (2.0 * h);
                }
            }
            for (name, gradient) in names.iter().zip(gradients) {
                rhs_parts.push(((*name).into(), gradient));
            }
        }
        let gain = self.tuning.r_inv * lin.b.transpose();
        let mut parts = Vec::with_capacity(rhs_parts.len());
        for (name, rhs) in rhs_parts {
            let lambda = self.shifted_costate(&lin, rhs)?;
            parts.push((name, gain * lambda));
        }
        let reference = self.point.u_target;
        let lambda = self.shifted_costate(&lin, self.rhs(&x, &lin.eval.penalty_gradient))?;
        let asked = reference + gain * lambda;
        if !crate::linalg::all_finite(&asked) {
            return Err(FlopError::NonFiniteOutput);
        }
        let given = match &self.input_limits {
            Some((lower, upper)) => super::saturation::saturate(
                self.saturation,
                &self.saturation_groups,
                asked,
                &reference,
                lower,
                upper,
            ),
            None => asked,
        };
        Ok(Push {
            asked,
            given,
            reference,
            parts,
        })
    }
}
