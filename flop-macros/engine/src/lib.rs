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
//!    the plan alone; [`shared`]: an invocation's `shared` block as plain Rust
//!    functions.
//!
//! The functions of the DSL, with their value and derivative rules, are one table,
//! [`ops`]; the errors of every stage are collected by [`errors`].
//!
//! An invocation holds one or more plants, after at most one `shared` block of
//! parameters and helpers ([`ast::Invocation`]); each plant goes through the pipeline
//! on its own, with the shared block.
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
pub mod ir;
pub mod lower;
pub mod names;
pub mod ops;
pub mod plan;
pub mod reciprocal;
pub mod shared;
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
    let invocation: ast::Invocation = syn::parse2(input).map_err(|e| (vec![e], None))?;
    let clashes = ast::check_item_names(&invocation);
    if !clashes.errors.is_empty() {
        return Err((clashes.errors, None));
    }
    let ast::Invocation { shared, mut plants } = invocation;
    if plants.len() != 1 {
        let second = plants.swap_remove(1);
        return Err((
            vec![syn::Error::new(
                second.span,
                "`analyse` takes one plant; `expand` takes an invocation of several",
            )],
            None,
        ));
    }
    analyse_plant(plants.pop().expect("one plant"), shared.as_ref())
}

/// The plants of an invocation, each as an invocation of its own: its name, and its
/// tokens after those of the invocation's `shared` block (if any), so that each
/// expands or analyses alone. Split at the token level (an item ends at its braces),
/// so that the tokens, spans among them, are the user's own; a plant whose name
/// cannot be told is named `?`.
pub fn split(input: TokenStream) -> Vec<(String, TokenStream)> {
    use proc_macro2::{Delimiter, TokenTree};
    let mut items: Vec<Vec<TokenTree>> = Vec::new();
    let mut current: Vec<TokenTree> = Vec::new();
    for tt in input {
        let ends = matches!(&tt, TokenTree::Group(g) if g.delimiter() == Delimiter::Brace);
        current.push(tt);
        if ends {
            items.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        items.push(current);
    }
    // An item's idents outside its groups: `shared NAME` or the plant's `NAME`.
    let idents = |item: &[TokenTree]| -> Vec<String> {
        item.iter()
            .filter_map(|tt| match tt {
                TokenTree::Ident(i) => Some(i.to_string()),
                _ => None,
            })
            .collect()
    };
    let mut shared = TokenStream::new();
    let mut plants = Vec::new();
    for item in items {
        let names = idents(&item);
        let n = names.len();
        if n >= 2 && names[n - 2] == "shared" {
            shared.extend(item);
            continue;
        }
        let name = names.last().cloned().unwrap_or_else(|| "?".into());
        let mut tokens = shared.clone();
        tokens.extend(item);
        plants.push((name, tokens));
    }
    plants
}

/// Lowers and differentiates one plant of an invocation, with its `shared` block.
pub fn analyse_plant(
    def: ast::PlantDef,
    shared: Option<&ast::SharedDef>,
) -> Result<Analysis, Failure> {
    let checked = errors::collect(|cx| {
        let mut model = lower::lower(def, shared, cx)?;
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

/// Expands a `plant!` invocation: for each plant the generated items, or its errors
/// and a stub; and the `shared` block's module of helper functions.
pub fn expand(input: TokenStream) -> TokenStream {
    if let Err(e) = span::check_nesting(&input) {
        return e.to_compile_error();
    }
    let invocation: ast::Invocation = match syn::parse2(input) {
        Ok(i) => i,
        Err(e) => return e.to_compile_error(),
    };
    // Items whose names clash are reported and left out; the rest expands.
    let clashes = ast::check_item_names(&invocation);
    let ast::Invocation { shared, plants } = invocation;
    // Errors of every plant and of the shared block, each once: a mistake in a shared
    // helper is met by every plant that calls it.
    let mut errors: Vec<syn::Error> = clashes.errors;
    let mut report = |new: Vec<syn::Error>| {
        for e in new {
            let key = |e: &syn::Error| (e.to_string(), format!("{:?}", e.span()));
            if !errors.iter().any(|old| key(old) == key(&e)) {
                errors.push(e);
            }
        }
    };
    let mut items = Vec::new();
    if let Some(s) = shared.as_ref().filter(|_| !clashes.drop_shared) {
        let (module, found) = shared::emit_shared(s);
        report(found);
        items.push(module);
    }
    for (index, def) in plants.into_iter().enumerate() {
        if clashes.dropped_plants.contains(&index) {
            continue;
        }
        match analyse_plant(def, shared.as_ref()) {
            Ok(mut a) => {
                let plan = a.plan();
                items.push(emit::emit(&a.model, &plan));
            }
            Err((found, model)) => {
                report(found);
                if let Some(mut model) = model {
                    let plan = plan::stub(&mut model);
                    items.push(emit::emit(&model, &plan));
                }
            }
        }
    }
    let errors = errors.iter().map(syn::Error::to_compile_error);
    quote::quote! { #(#errors)* #(#items)* }
}
