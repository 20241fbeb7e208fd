//! The structure-aware costate solves: straight-line Gaussian elimination of
//! (Φ̃ᵀ + g I) λ = r (eq 84) and of the S-weighted law's [Φ̃ᵀ(I − S B R₁⁻¹Bᵀ) + g I] λ = r
//! (eq 97), touching only the entries that can be non-zero.
//!
//! The generator knows which entries of Φ = ∂φ/∂x and of ∂(h u)/∂x are identically zero,
//! hence the sparsity of Φ̃ᵀ + g I (Φ̃ = Φ + ∂(h u)/∂x, any linearisation point). The
//! elimination plan is made here, at compile time: the natural pivot order, the fill it
//! creates, and one `let` per surviving update, so the emitted code has no loops, no
//! branches and no operations on structural zeros. It does not pivot: it returns the
//! smallest |pivot| too, and the runtime falls back to the pivoted solve of
//! `flop_runtime::linalg` when that pivot is small against the matrix
//! (`FlopController`, `STRUCTURED_PIVOT_RATIO`).
//!
//! The plan ([`Elimination`], made by [`plan_shifted`] and [`plan_weighted`] in the
//! planning stage) is data: its steps are counted by [`Elimination::cost`] and written
//! out by [`emit_shifted`] and [`emit_weighted`].

// Elimination reads rows i and k of the same column j: index loops say it plainly.
#![allow(clippy::needless_range_loop)]

use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};

/// The sparsity of M = Φ̃ᵀ + g I from that of Φ̃ (`phi_tilde[i][j]`: whether Φ̃_ij can
/// be non-zero): M_ij can be non-zero iff Φ̃_ji can or i = j.
pub fn system_pattern(phi_tilde: &[Vec<bool>]) -> Vec<Vec<bool>> {
    let n = phi_tilde.len();
    (0..n)
        .map(|i| (0..n).map(|j| i == j || phi_tilde[j][i]).collect())
        .collect()
}

/// The sparsity of the S-weighted law's system M = Φ̃ᵀ T + g I, T = I − S B R₁⁻¹ Bᵀ
/// (eq 97), for any S and R (run-time values) and a B whose rows outside `input_rows`
/// are zero: T_kj can be non-zero iff k = j or row j of B can be, so M_ij can be
/// non-zero iff i = j, Φ̃_ji can be, or row j of B can be and state i enters some rate
/// (a column i of Φ̃ that is not all zero).
pub fn weighted_system_pattern(phi_tilde: &[Vec<bool>], input_rows: &[bool]) -> Vec<Vec<bool>> {
    let n = phi_tilde.len();
    let enters = |i: usize| (0..n).any(|k| phi_tilde[k][i]);
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| i == j || phi_tilde[j][i] || (input_rows[j] && enters(i)))
                .collect()
        })
        .collect()
}

/// What the plan does, counted: for the docs and the tests.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PlanCost {
    /// Entries of M that can be non-zero before elimination.
    pub nonzeros: usize,
    /// Entries that elimination turns from zero to non-zero.
    pub fill: usize,
    /// Multiplications and additions of the elimination and back substitution.
    pub flops: usize,
}

/// One statement of a planned elimination, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Step {
    /// `inv_k`, the reciprocal of pivot k: `shift.inv()` when the pivot is still its
    /// load g, else `1.0 / a_k_k`.
    Invert { k: usize, by_shift: bool },
    /// `f_i_k = a_i_k · inv_k`.
    Factor { i: usize, k: usize },
    /// `a_i_j −= f_i_k · a_k_j`; `fill`: a_i_j was a structural zero, now −f_i_k · a_k_j.
    Update {
        i: usize,
        j: usize,
        k: usize,
        fill: bool,
    },
    /// `b_i −= f_i_k · b_k`.
    Rhs { i: usize, k: usize },
}

/// Gaussian elimination of M λ = r planned for M's pattern: natural pivot order, no
/// pivoting, fill tracked, one statement per surviving update; then back substitution.
#[derive(Clone, Debug)]
pub struct Elimination {
    /// Entries of M that can be non-zero before elimination.
    nonzeros: usize,
    /// The pattern after fill: which entries back substitution reads.
    filled: Vec<Vec<bool>>,
    steps: Vec<Step>,
    /// `divides[k]`: pivot k is used by its own unknown only, which divides by it
    /// rather than forming a reciprocal.
    divides: Vec<bool>,
}

/// Plans the elimination of M λ = r for M's `pattern`; `known_inverse[k]`: the load of
/// `a_k_k` is the shift g, whose reciprocal `shift.inv()` is at hand.
fn plan_elimination(pattern: &[Vec<bool>], known_inverse: &[bool]) -> Elimination {
    let n = pattern.len();
    let mut p = pattern.to_vec();
    let mut steps = Vec::new();
    // Whether the pivot a_k_k is still its load (no update has reached it), and whether
    // the back substitution divides by it (no reciprocal was formed).
    let mut pristine = vec![true; n];
    let mut divides = vec![false; n];
    for k in 0..n {
        if pristine[k] && known_inverse[k] {
            steps.push(Step::Invert { k, by_shift: true });
        } else if (k + 1..n).any(|i| p[i][k]) {
            steps.push(Step::Invert { k, by_shift: false });
        } else {
            divides[k] = true;
        }
        for i in k + 1..n {
            if !p[i][k] {
                continue;
            }
            steps.push(Step::Factor { i, k });
            for j in k + 1..n {
                if !p[k][j] {
                    continue;
                }
                let fill = !p[i][j];
                if fill {
                    p[i][j] = true;
                } else {
                    pristine[i] &= i != j;
                }
                steps.push(Step::Update { i, j, k, fill });
            }
            steps.push(Step::Rhs { i, k });
        }
    }
    Elimination {
        nonzeros: pattern.iter().flatten().filter(|&&v| v).count(),
        filled: p,
        steps,
        divides,
    }
}

impl Elimination {
    /// What the plan does, counted.
    pub fn cost(&self) -> PlanCost {
        let n = self.filled.len();
        let mut cost = PlanCost {
            nonzeros: self.nonzeros,
            ..PlanCost::default()
        };
        for step in &self.steps {
            match *step {
                Step::Invert { .. } => {}
                Step::Factor { .. } | Step::Rhs { .. } => cost.flops += 1,
                Step::Update { fill, .. } => {
                    cost.flops += 2;
                    cost.fill += usize::from(fill);
                }
            }
        }
        for k in 0..n {
            cost.flops += 1 + 2 * (k + 1..n).filter(|&j| self.filled[k][j]).count();
        }
        cost
    }
}

/// The elimination plan's cost for a pattern of M.
pub fn plan_cost(pattern: &[Vec<bool>]) -> PlanCost {
    plan_elimination(pattern, &vec![false; pattern.len()]).cost()
}

fn a(i: usize, j: usize) -> Ident {
    format_ident!("a_{}_{}", i, j)
}

/// The planned solve of (Φ̃ᵀ + g I) λ = r (eq 84) for the pattern of Φ̃.
pub struct ShiftedSolve {
    /// `phi_tilde[i][j]`: whether Φ̃_ij can be non-zero.
    phi_tilde: Vec<Vec<bool>>,
    elimination: Elimination,
}

/// Plans the solve of (Φ̃ᵀ + g I) λ = r. A pivot that is g alone (Φ̃_kk ≡ 0, no update
/// reaches it) is inverted once per controller, by `shift.inv()`, not once per step.
pub fn plan_shifted(phi_tilde: &[Vec<bool>]) -> ShiftedSolve {
    let pattern = system_pattern(phi_tilde);
    let known_inverse: Vec<bool> = (0..pattern.len()).map(|k| !phi_tilde[k][k]).collect();
    ShiftedSolve {
        phi_tilde: phi_tilde.to_vec(),
        elimination: plan_elimination(&pattern, &known_inverse),
    }
}

/// The body of `solve_shifted_transpose(&self, phi, shift, rhs) -> (SVector, Pivots)`:
/// the solution, the smallest |pivot| and the size of the terms, max(|g|, max |Φ̃_ij|).
pub fn emit_shifted(solve: &ShiftedSolve) -> TokenStream {
    let phi_tilde = &solve.phi_tilde;
    let pattern = system_pattern(phi_tilde);
    let mut loads = vec![quote!(let g = shift.g();)];
    for (i, row) in pattern.iter().enumerate() {
        for (j, &nonzero) in row.iter().enumerate() {
            if !nonzero {
                continue;
            }
            let name = a(i, j);
            let (li, lj) = (Literal::usize_unsuffixed(i), Literal::usize_unsuffixed(j));
            // M_ij = Φ̃_ji (+ g on the diagonal); a diagonal with Φ̃_ii ≡ 0 is g alone.
            loads.push(match (i == j, phi_tilde[i][i]) {
                (true, true) => quote!(let #name = phi[(#lj, #li)] + g;),
                (true, false) => quote!(let #name = g;),
                (false, _) => quote!(let #name = phi[(#lj, #li)];),
            });
        }
    }
    // The size of the terms: |g| and the entries of Φ̃ that can be non-zero. A pivot
    // is judged against them, so that a sum that cancelled (Φ̃_ii + g ≈ 0) counts as
    // small even when it is the only entry of its row.
    let mut terms = vec![quote!(g)];
    for (i, row) in phi_tilde.iter().enumerate() {
        for (j, &nonzero) in row.iter().enumerate() {
            if nonzero {
                let (li, lj) = (Literal::usize_unsuffixed(i), Literal::usize_unsuffixed(j));
                terms.push(quote!(phi[(#li, #lj)]));
            }
        }
    }
    emit_elimination(&solve.elimination, loads, terms)
}

/// The planned solve of the S-weighted law's system (eq 97).
pub struct WeightedSolve {
    /// The pattern of M.
    pattern: Vec<Vec<bool>>,
    elimination: Elimination,
}

/// Plans M λ = r for an assembled M with the pattern of [`weighted_system_pattern`].
pub fn plan_weighted(phi_tilde: &[Vec<bool>], input_rows: &[bool]) -> WeightedSolve {
    let pattern = weighted_system_pattern(phi_tilde, input_rows);
    let elimination = plan_elimination(&pattern, &vec![false; pattern.len()]);
    WeightedSolve {
        pattern,
        elimination,
    }
}

/// The body of `solve_weighted_system(&self, system, rhs) -> (SVector, Pivots)`; the
/// size of the terms is max |M_ij| over the pattern.
pub fn emit_weighted(solve: &WeightedSolve) -> TokenStream {
    let mut loads = Vec::new();
    let mut terms = Vec::new();
    for (i, row) in solve.pattern.iter().enumerate() {
        for (j, &nonzero) in row.iter().enumerate() {
            if nonzero {
                let name = a(i, j);
                let (li, lj) = (Literal::usize_unsuffixed(i), Literal::usize_unsuffixed(j));
                loads.push(quote!(let #name = system[(#li, #lj)];));
                terms.push(quote!(#name));
            }
        }
    }
    emit_elimination(&solve.elimination, loads, terms)
}

/// The straight-line code of a planned elimination: `loads` bind each entry that can
/// be non-zero to `a_i_j`; the largest |term| of `terms` is the size of the terms, the
/// pivots' yardstick. Returns λ and its `Pivots`.
fn emit_elimination(
    plan: &Elimination,
    loads: Vec<TokenStream>,
    terms: Vec<TokenStream>,
) -> TokenStream {
    let n = plan.filled.len();
    let mut code = loads;
    code.push(quote!(let scale = ::flop_runtime::linalg::largest_magnitude([#(#terms),*]);));
    let b = |i: usize| format_ident!("b_{}", i);
    let inv = |k: usize| format_ident!("inv_{}", k);
    let f = |i: usize, k: usize| format_ident!("f_{}_{}", i, k);
    for i in 0..n {
        let (bi, li) = (b(i), Literal::usize_unsuffixed(i));
        code.push(quote!(let #bi = rhs[#li];));
    }
    for step in &plan.steps {
        code.push(match *step {
            Step::Invert { k, by_shift: true } => {
                let invk = inv(k);
                quote!(let #invk = shift.inv();)
            }
            Step::Invert { k, by_shift: false } => {
                let (invk, akk) = (inv(k), a(k, k));
                quote!(let #invk = 1.0 / #akk;)
            }
            Step::Factor { i, k } => {
                let (fik, aik, invk) = (f(i, k), a(i, k), inv(k));
                quote!(let #fik = #aik * #invk;)
            }
            Step::Update { i, j, k, fill } => {
                let (aij, fik, akj) = (a(i, j), f(i, k), a(k, j));
                if fill {
                    quote!(let #aij = -(#fik * #akj);)
                } else {
                    quote!(let #aij = #aij - #fik * #akj;)
                }
            }
            Step::Rhs { i, k } => {
                let (bi, fik, bk) = (b(i), f(i, k), b(k));
                quote!(let #bi = #bi - #fik * #bk;)
            }
        });
    }
    let y = |k: usize| format_ident!("y_{}", k);
    for k in (0..n).rev() {
        let (yk, bk, invk) = (y(k), b(k), inv(k));
        let terms: Vec<TokenStream> = (k + 1..n)
            .filter(|&j| plan.filled[k][j])
            .map(|j| {
                let (akj, yj) = (a(k, j), y(j));
                quote!(- #akj * #yj)
            })
            .collect();
        let sum = if terms.is_empty() {
            quote!(#bk)
        } else {
            quote!((#bk #(#terms)*))
        };
        let akk = a(k, k);
        code.push(if plan.divides[k] {
            quote!(let #yk = #sum / #akk;)
        } else {
            quote!(let #yk = #sum * #invk;)
        });
    }
    let pivots = (0..n).map(|k| a(k, k));
    let ys = (0..n).map(y);
    let len = Literal::usize_unsuffixed(n);
    quote! {
        #(#code)*
        (
            ::flop_runtime::SVector::<f64, #len>::from([#(#ys),*]),
            ::flop_runtime::Pivots {
                smallest: ::flop_runtime::linalg::smallest_magnitude([#(#pivots),*]),
                scale,
            },
        )
    }
}
