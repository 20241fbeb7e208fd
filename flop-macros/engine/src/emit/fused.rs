//! The fused evaluation's body: φ, Φ, h and γ in one pass, every temporary shared.

use proc_macro2::{Literal, TokenStream};
use quote::quote;

use super::body::{index_pair, Body};
use crate::lower::Model;
use crate::plan::BodyPlan;

/// A fused evaluation's body from its roots (φ, a Jacobian, h and γ, in the order of
/// [`crate::derive::Derived::fused_roots`]): one straight-line body sharing every
/// temporary, returning a `FusedEval`.
pub(super) fn fused_body(model: &Model, plan: &BodyPlan) -> TokenStream {
    let roots = &plan.roots[..];
    let (nn, mm) = (model.states.len(), model.inputs.len());
    let (n, m) = (Literal::usize_unsuffixed(nn), Literal::usize_unsuffixed(mm));
    let mut body = Body::new(model, &plan.names);
    let (lets, exprs) = body.emit(roots);
    let mut exprs = exprs.into_iter().zip(roots.iter().copied());
    let phi_e: Vec<_> = exprs.by_ref().take(nn).map(|(e, _)| e).collect();
    let mut sets_phi = Vec::new();
    for (k, (e, r)) in exprs.by_ref().take(nn * nn).enumerate() {
        if model.graph.as_const(r) != Some(0.0) {
            let (i, j) = index_pair(k, nn);
            sets_phi.push(quote!(phi_jacobian[(#i, #j)] = #e;));
        }
    }
    let mut sets_h = Vec::new();
    for (k, (e, r)) in exprs.by_ref().take(nn * mm).enumerate() {
        if model.graph.as_const(r) != Some(0.0) {
            let (i, j) = index_pair(k, mm);
            sets_h.push(quote!(input_matrix[(#i, #j)] = #e;));
        }
    }
    let gamma_e: Vec<_> = exprs.map(|(e, _)| e).collect();
    let mut_phi = if sets_phi.is_empty() {
        quote!()
    } else {
        quote!(mut)
    };
    let mut_h = if sets_h.is_empty() {
        quote!()
    } else {
        quote!(mut)
    };
    quote! {
        #lets
        let #mut_phi phi_jacobian = ::flop_runtime::SMatrix::<f64, #n, #n>::zeros();
        #(#sets_phi)*
        let #mut_h input_matrix = ::flop_runtime::SMatrix::<f64, #n, #m>::zeros();
        #(#sets_h)*
        ::flop_runtime::FusedEval {
            drift: ::flop_runtime::SVector::<f64, #n>::from([#(#phi_e),*]),
            phi_jacobian,
            input_matrix,
            penalty_gradient: ::flop_runtime::SVector::<f64, #n>::from([#(#gamma_e),*]),
        }
    }
}
