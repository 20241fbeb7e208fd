//! What a controller caches, and what determines it.
//!
//! - [`Tuning`]: the cost's weights and G (R⁻¹, Q's diagonal, G = −I/Δτ or a given G,
//!   the law the cost calls for). Rebuilt by a new cost.
//! - [`Operating`]: the operating point, from the target, the reference and the
//!   plant's dynamics (u_T, B, 𝒜, the offset, R⁻¹Bᵀ, the S-weighted law's matrices).
//!   Rebuilt by a new target, reference or cost, and by a parameter the dynamics read;
//!   a parameter only the penalties read changes nothing here.
//!
//! Both are built into new values and swapped in only when every check passed, so a
//! rejected change leaves the controller as it was. Neither allocates.

use nalgebra::{SMatrix, SVector};

use super::linearisation::InputLinearisation;
use super::weighted::STerms;
use crate::equilibrium;
use crate::error::FlopError;
use crate::linalg;
use crate::plant::{CostSpec, Plant, Shift};
use crate::validate::{checked_cost, Known};

/// Where u_T comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum InputReference<const N: usize, const M: usize> {
    /// The input that holds the target, which must be an equilibrium.
    Equilibrium,
    /// Given (eq 111's 0): the target need not be an equilibrium.
    Given(SVector<f64, M>),
    /// A moving reference with rate ẋ_T: the feed-forward B⁺(ẋ_T − φ(x_T) − C).
    Moving(SVector<f64, N>),
}

/// Which law the cost calls for.
#[derive(Clone, Copy, Debug)]
pub(super) enum Law<const N: usize, const M: usize> {
    /// Eq 84.
    Plain,
    /// Eq 97, with its matrices for the B at the target (re-made every step when
    /// re-linearising).
    Weighted(STerms<N, M>),
    /// Eq 108-110.
    InputPenalty,
}

/// What the cost's weights and G determine.
#[derive(Clone, Copy, Debug)]
pub(super) struct Tuning<const N: usize, const M: usize> {
    /// G.
    pub g: SMatrix<f64, N, N>,
    /// g when G = g I (as −I/Δτ is): the costate system is then Φ̃ᵀ + g I, which the
    /// plant's planned elimination handles.
    pub g_shift: Option<Shift>,
    /// Q's diagonal when Q is diagonal (as the DSL's `diag(..)` makes it).
    pub q_diagonal: Option<SVector<f64, N>>,
    /// R⁻¹.
    pub r_inv: SMatrix<f64, M, M>,
}

impl<const N: usize, const M: usize> Tuning<N, M> {
    /// Checks `cost` (finite, Δτ > 0, Q and S ⪰ 0, R ≻ 0) and that plant `P` can run
    /// its law, and takes G = `custom_g`, or −I/Δτ.
    pub fn new<P: Plant<N, M>>(
        cost: &CostSpec<N, M>,
        custom_g: Option<&SMatrix<f64, N, N>>,
    ) -> Result<Self, FlopError> {
        let r_inv = checked_cost(cost, None)?;
        Self::from_checked::<P>(cost, custom_g, r_inv)
    }

    /// The tuning of `cost`, which replaces `old` (this tuning's cost), G = −I/Δτ: the
    /// weights `cost` shares with `old` are not checked again and R⁻¹ is kept when R
    /// is, so a change of Δτ or of one weight costs what it changes.
    pub fn reweighted<P: Plant<N, M>>(
        &self,
        old: &CostSpec<N, M>,
        cost: &CostSpec<N, M>,
    ) -> Result<Self, FlopError> {
        let known = Known {
            cost: old,
            r_inv: &self.r_inv,
        };
        let r_inv = checked_cost(cost, Some(known))?;
        Self::from_checked::<P>(cost, None, r_inv)
    }

    /// The tuning of a checked `cost` with its R⁻¹.
    fn from_checked<P: Plant<N, M>>(
        cost: &CostSpec<N, M>,
        custom_g: Option<&SMatrix<f64, N, N>>,
        r_inv: SMatrix<f64, M, M>,
    ) -> Result<Self, FlopError> {
        if has_s(cost) && P::HAS_INPUT_PENALTY {
            return Err(FlopError::UnsupportedCost {
                law: "input-penalty law (eq 108-110)",
                term: "a non-zero S together with g(u)",
                hint: "use S or an input penalty, not both",
            });
        }
        let g = match custom_g {
            Some(g) => *g,
            None => -SMatrix::identity() / cost.dtau,
        };
        Ok(Self {
            g,
            g_shift: scalar_shift(&g),
            q_diagonal: linalg::is_diagonal(&cost.q).then(|| cost.q.diagonal()),
            r_inv,
        })
    }
}

/// Whether the cost weights the state rate (S ≠ 0: the law of eq 97).
fn has_s<const N: usize, const M: usize>(cost: &CostSpec<N, M>) -> bool {
    cost.s.iter().any(|&v| v != 0.0)
}

/// g when `g` = g I.
pub(super) fn scalar_shift<const N: usize>(g: &SMatrix<f64, N, N>) -> Option<Shift> {
    let shift = g[(0, 0)];
    (0..N)
        .all(|i| (0..N).all(|j| g[(i, j)] == if i == j { shift } else { 0.0 }))
        .then(|| Shift::new(shift))
}

/// What the target, the reference and the plant's dynamics determine.
#[derive(Clone, Copy, Debug)]
pub(super) struct Operating<const N: usize, const M: usize> {
    /// u_T.
    pub u_target: SVector<f64, M>,
    /// B = h(x_T).
    pub b: SMatrix<f64, N, M>,
    /// 𝒜 = ∂(h u_T)/∂x at x_T ([`InputLinearisation::AtTarget`]), else zero.
    pub input_jacobian: SMatrix<f64, N, N>,
    /// C − 𝒜 x_T: d(x) = φ(x) + 𝒜 x + this, for the fixed linearisations.
    pub offset: SVector<f64, N>,
    /// R⁻¹Bᵀ for this B.
    pub gain: SMatrix<f64, M, N>,
    /// ẋ_T (zero for a fixed target).
    pub target_rate: SVector<f64, N>,
    /// The part of ẋ_T no input gives.
    pub reference_residual: f64,
    /// The law and its matrices.
    pub law: Law<N, M>,
    /// Whether the step is the hot path: eq 84 with a fixed B and 𝒜 = 0, so Φ̃ = Φ.
    pub fast: bool,
}

impl<const N: usize, const M: usize> Operating<N, M> {
    /// The operating point of `plant` for `cost` (its target) and `tuning`.
    pub fn new<P: Plant<N, M>>(
        plant: &P,
        cost: &CostSpec<N, M>,
        tuning: &Tuning<N, M>,
        linearisation: InputLinearisation,
        reference: &InputReference<N, M>,
    ) -> Result<Self, FlopError> {
        let x_t = &cost.target;
        if !linalg::all_finite(x_t) {
            return Err(FlopError::NonFiniteSetting { what: "the target" });
        }
        let (u_target, b, target_rate, reference_residual) = match reference {
            InputReference::Equilibrium => {
                let held = equilibrium::target_input(plant, x_t)?;
                (held.input, held.b, SVector::zeros(), held.residual)
            }
            InputReference::Given(u) => {
                if !linalg::all_finite(u) {
                    return Err(FlopError::NonFiniteSetting {
                        what: "input reference",
                    });
                }
                let b = plant.input_matrix(x_t);
                if !linalg::all_finite(&b) {
                    return Err(FlopError::NonFiniteTarget);
                }
                (*u, b, SVector::zeros(), 0.0)
            }
            InputReference::Moving(rate) => {
                if !linalg::all_finite(rate) {
                    return Err(FlopError::NonFiniteSetting {
                        what: "the reference's rate",
                    });
                }
                let fed = equilibrium::reference_input(plant, x_t, rate)?;
                (fed.input, fed.b, *rate, fed.residual)
            }
        };
        let input_jacobian = match linearisation {
            InputLinearisation::AtTarget => plant.input_jacobian(x_t, &u_target),
            InputLinearisation::Constant | InputLinearisation::EveryStep => SMatrix::zeros(),
        };
        let offset = plant.offset() - input_jacobian * x_t;
        if !(linalg::all_finite(&input_jacobian) && linalg::all_finite(&offset)) {
            return Err(FlopError::NonFiniteTarget);
        }
        let law = law_of::<P, N, M>(&b, cost)?;
        Ok(Self {
            u_target,
            b,
            input_jacobian,
            offset,
            gain: tuning.r_inv * b.transpose(),
            target_rate,
            reference_residual,
            law,
            fast: is_fast(&law, linearisation, &input_jacobian),
        })
    }

    /// This operating point under new weights, for a cost whose target (and reference
    /// and parameters) are this point's: u_T, B, 𝒜 and the offset are kept (they
    /// depend on the target alone), R⁻¹Bᵀ and the law's matrices re-made, the latter
    /// only when S or R changed (`old` the cost this point was made for).
    pub fn reweighted<P: Plant<N, M>>(
        &self,
        old: &CostSpec<N, M>,
        cost: &CostSpec<N, M>,
        tuning: &Tuning<N, M>,
        linearisation: InputLinearisation,
    ) -> Result<Self, FlopError> {
        let law = if old.s == cost.s && old.r == cost.r {
            self.law
        } else {
            law_of::<P, N, M>(&self.b, cost)?
        };
        Ok(Self {
            gain: tuning.r_inv * self.b.transpose(),
            law,
            fast: is_fast(&law, linearisation, &self.input_jacobian),
            ..*self
        })
    }
}

/// The law `cost` calls for, with its matrices for `b`.
fn law_of<P: Plant<N, M>, const N: usize, const M: usize>(
    b: &SMatrix<f64, N, M>,
    cost: &CostSpec<N, M>,
) -> Result<Law<N, M>, FlopError> {
    Ok(if P::HAS_INPUT_PENALTY {
        Law::InputPenalty
    } else if has_s(cost) {
        Law::Weighted(STerms::new(b, &cost.s, &cost.r)?)
    } else {
        Law::Plain
    })
}

/// Whether the step is the hot path: eq 84 with a fixed B and 𝒜 = 0.
fn is_fast<const N: usize, const M: usize>(
    law: &Law<N, M>,
    linearisation: InputLinearisation,
    input_jacobian: &SMatrix<f64, N, N>,
) -> bool {
    matches!(law, Law::Plain)
        && linearisation != InputLinearisation::EveryStep
        && input_jacobian.iter().all(|&v| v == 0.0)
}
