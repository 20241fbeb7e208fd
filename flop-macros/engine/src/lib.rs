//! The engine of the `plant!` macro, as plain library code.
//!
//! The pipeline, one module per stage:
//!
//! 1. [`ast`]: parse the DSL tokens into a model of the input;
//! 2. [`lower`]: resolve names, check declarations, build the expression [`graph`];
//! 3. [`mod@derive`]: the control-affine split and every Jacobian, by forward-mode
//!    differentiation ([`diff`]) on the graph, with simplification and sharing of
//!    equal subexpressions built into the graph's constructors;
//! 4. [`mod@plan`]: what each generated function evaluates, after its rewrites (one
//!    shared reciprocal per repeated divisor, [`reciprocal`]), and the structure-aware
//!    costate solves planned by [`solve`];
//! 5. [`emit`]: straight-line Rust for each generated function, from the model and
//!    the plan alone.
//!
//! The functions of the DSL, with their value and derivative rules, are one table,
//! [`ops`]; the errors of every stage are collected by [`errors`].
//!
//! [`expand`] runs the whole pipeline and never panics: every problem becomes a
//! `compile_error!` pointing at the user's tokens, next to a stub of the generated
//! types. The proc-macro crate `flop-macros` only forwards its input here.

// `!(v > 0.0)` is the deliberate spelling of "not a number greater than zero": it
// rejects NaN too, which `v <= 0.0` would let through.
#![warn(missing_docs)]
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod ast;
pub mod derive;
pub mod diff;
pub mod emit;
pub mod errors;
pub mod graph;
pub mod lower;
pub mod ops;
pub mod plan;
pub mod reciprocal;
pub mod solve;
pub mod span;

use proc_macro2::TokenStream;

pub use derive::Derived;
pub use lower::Model;
pub use plan::Plan;

/// A plant that went through the whole pipeline without errors.
pub struct Analysis {
    /// The lowered plant.
    pub model: Model,
    /// Its derived expressions.
    pub derived: Derived,
}

impl Analysis {
    /// Plans every generated function (adding the plan's nodes to the graph).
    pub fn plan(&mut self) -> Plan {
        plan::plan(&mut self.model, &self.derived)
    }
}

/// Why [`analyse`] failed: every error found, and the model when lowering got that
/// far (the stub is made from it).
pub type Failure = (Vec<syn::Error>, Option<Box<Model>>);

/// Parses, lowers and differentiates a plant. On failure, returns every error found,
/// and the model when it got that far (for the stub).
pub fn analyse(input: TokenStream) -> Result<Analysis, Failure> {
    span::check_nesting(&input).map_err(|e| (vec![e], None))?;
    let def: ast::PlantDef = syn::parse2(input).map_err(|e| (vec![e], None))?;
    let checked = errors::collect(|cx| {
        let mut model = lower::lower(def, cx)?;
        // Derive even after lowering errors (faulty terms were replaced by 0), so that
        // a non-affine input is reported together with them.
        let derived = derive::derive(&mut model, cx);
        Some(Analysis { model, derived })
    });
    match checked {
        Ok(Some(analysis)) => Ok(analysis),
        // Lowering returns no model only after reporting why; should that ever fail,
        // the user still gets an error rather than nothing.
        Ok(None) => Err((
            vec![syn::Error::new(
                proc_macro2::Span::call_site(),
                "this plant could not be lowered; please report it",
            )],
            None,
        )),
        Err(failed) => Err((failed.errors, failed.partial.map(|a| Box::new(a.model)))),
    }
}

/// Expands a `plant!` invocation: the generated items, or the errors and a stub.
pub fn expand(input: TokenStream) -> TokenStream {
    match analyse(input) {
        Ok(mut a) => {
            let plan = a.plan();
            emit::emit(&a.model, &plan)
        }
        Err((errors, model)) => {
            let errors = errors.iter().map(syn::Error::to_compile_error);
            let stub = model.map(|mut model| {
                let plan = plan::stub(&mut model);
                emit::emit(&model, &plan)
            });
            quote::quote! { #(#errors)* #stub }
        }
    }
}
