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

/// The elimination plan's cost for a pattern of M.
pub fn plan_cost(pattern: &[Vec<bool>]) -> PlanCost {
    let n = pattern.len();
    let mut p = pattern.to_vec();
    let mut cost = PlanCost {
        nonzeros: p.iter().flatten().filter(|&&v| v).count(),
        ..PlanCost::default()
    };
    for k in 0..n {
        for i in k + 1..n {
            if !p[i][k] {
                continue;
            }
            cost.flops += 2; // the factor and the right-hand side update
            for j in k + 1..n {
                if p[k][j] {
                    if !p[i][j] {
                        p[i][j] = true;
                        cost.fill += 1;
                    }
                    cost.flops += 2;
                }
            }
        }
        cost.flops += 1 + 2 * (k + 1..n).filter(|&j| p[k][j]).count();
    }
    cost
}

fn a(i: usize, j: usize) -> Ident {
    format_ident!("a_{}_{}", i, j)
}

/// The body of `solve_shifted_transpose(&self, phi, shift, rhs) -> (SVector, Pivots)`
/// for the pattern of Φ̃: the solution, the smallest |pivot| and the size of the terms,
/// max(|g|, max |Φ̃_ij|). A pivot that is g alone (Φ̃_kk ≡ 0, no update reaches it) is
/// inverted once per controller, by `shift.inv()`, not once per step.
pub fn emit_solve(phi_tilde: &[Vec<bool>]) -> TokenStream {
    let pattern = system_pattern(phi_tilde);
    let mut loads = vec![quote!(let g = shift.g();)];
    let known_inverse: Vec<bool> = (0..pattern.len()).map(|k| !phi_tilde[k][k]).collect();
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
    eliminate(&pattern, loads, terms, &known_inverse)
}

/// The body of `solve_weighted_system(&self, system, rhs) -> (SVector, Pivots)`: M λ =
/// rhs for an assembled M with the pattern of [`weighted_system_pattern`]; the size of
/// the terms is max |M_ij| over that pattern.
pub fn emit_weighted_solve(phi_tilde: &[Vec<bool>], input_rows: &[bool]) -> TokenStream {
    let pattern = weighted_system_pattern(phi_tilde, input_rows);
    let mut loads = Vec::new();
    let mut terms = Vec::new();
    for (i, row) in pattern.iter().enumerate() {
        for (j, &nonzero) in row.iter().enumerate() {
            if nonzero {
                let name = a(i, j);
                let (li, lj) = (Literal::usize_unsuffixed(i), Literal::usize_unsuffixed(j));
                loads.push(quote!(let #name = system[(#li, #lj)];));
                terms.push(quote!(#name));
            }
        }
    }
    eliminate(&pattern, loads, terms, &vec![false; pattern.len()])
}

/// The elimination of M λ = rhs for M's `pattern`: `loads` bind each entry that can be
/// non-zero to `a_i_j`; the largest |term| of `terms` is the size of the terms, the
/// pivots' yardstick; `known_inverse[k]`: the load of `a_k_k` is the shift g, whose
/// reciprocal `shift.inv()` is at hand. Natural pivot order, fill tracked, one `let` per
/// surviving update; a pivot used once (by its own unknown) divides rather than forms
/// a reciprocal. Returns λ and its `Pivots`.
fn eliminate(
    pattern: &[Vec<bool>],
    loads: Vec<TokenStream>,
    terms: Vec<TokenStream>,
    known_inverse: &[bool],
) -> TokenStream {
    let n = pattern.len();
    let mut p = pattern.to_vec();
    let mut code = loads;
    code.push(quote!(let scale = ::flop_runtime::linalg::largest_magnitude([#(#terms),*]);));
    let b = |i: usize| format_ident!("b_{}", i);
    let inv = |k: usize| format_ident!("inv_{}", k);
    for i in 0..n {
        let (bi, li) = (b(i), Literal::usize_unsuffixed(i));
        code.push(quote!(let #bi = rhs[#li];));
    }
    // Whether the pivot a_k_k is still its load (no update has reached it), and whether
    // the back substitution divides by it (no reciprocal was formed).
    let mut pristine = vec![true; n];
    let mut divides = vec![false; n];
    for k in 0..n {
        let (akk, invk, bk) = (a(k, k), inv(k), b(k));
        if pristine[k] && known_inverse[k] {
            code.push(quote!(let #invk = shift.inv();));
        } else if (k + 1..n).any(|i| p[i][k]) {
            code.push(quote!(let #invk = 1.0 / #akk;));
        } else {
            divides[k] = true;
        }
        for i in k + 1..n {
            if !p[i][k] {
                continue;
            }
            let f = format_ident!("f_{}_{}", i, k);
            let aik = a(i, k);
            code.push(quote!(let #f = #aik * #invk;));
            for j in k + 1..n {
                if !p[k][j] {
                    continue;
                }
                let (aij, akj) = (a(i, j), a(k, j));
                if p[i][j] {
                    pristine[i] &= i != j;
                    code.push(quote!(let #aij = #aij - #f * #akj;));
                } else {
                    p[i][j] = true;
                    code.push(quote!(let #aij = -(#f * #akj);));
                }
            }
            let bi = b(i);
            code.push(quote!(let #bi = #bi - #f * #bk;));
        }
    }
    let y = |k: usize| format_ident!("y_{}", k);
    for k in (0..n).rev() {
        let (yk, bk, invk) = (y(k), b(k), inv(k));
        let terms: Vec<TokenStream> = (k + 1..n)
            .filter(|&j| p[k][j])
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
        code.push(if divides[k] {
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
