//! The plant's named items beside its functions: the outputs and their `Outputs`
//! implementation, the named indices of the states and inputs, and the named penalty
//! terms.

use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};

use super::body::{matrix, vector, Body};
use crate::lower::Model;
use crate::plan::{BodyPlan, Plan};

/// The outputs y = c(x) of the `output` section: their bodies in the plant's module and
/// the `Outputs` implementation that calls them.
pub(super) struct OutputItems {
    /// The plant's number of states.
    n: Literal,
    /// The outputs' names, in order.
    names: Vec<String>,
    /// Which states the outputs read.
    states: Vec<bool>,
    /// The body of c(x).
    value: TokenStream,
    /// The body of ∂c/∂x.
    jacobian: TokenStream,
}

/// The output items, or `None` when the plant declares no `output` section.
pub(super) fn output_items(model: &Model, plan: &Plan) -> Option<OutputItems> {
    let k = model.outputs.len();
    if k == 0 {
        return None;
    }
    let n = model.states.len();
    let mut body = Body::new(model, &plan.outputs.names);
    let (lets, exprs) = body.emit(&plan.outputs.roots);
    Some(OutputItems {
        n: Literal::usize_unsuffixed(n),
        names: model.outputs.iter().map(|(o, _)| o.to_string()).collect(),
        states: plan.output_states.clone(),
        value: vector(lets, exprs, k),
        jacobian: matrix(model, &plan.output_jacobian, k, n),
    })
}

impl OutputItems {
    /// `pub fn output(params, state)` and `pub fn output_jacobian(params, state)`, in
    /// the module.
    pub(super) fn bodies(&self, params: &Ident) -> TokenStream {
        let (n, k) = (&self.n, Literal::usize_unsuffixed(self.names.len()));
        let (value, jacobian) = (&self.value, &self.jacobian);
        quote! {
            /// The outputs y = c(x).
            #[inline]
            pub fn output(params: &#params, state: &::flop_runtime::SVector<f64, #n>) -> ::flop_runtime::SVector<f64, #k> {
                #value
            }

            /// ∂c/∂x, outputs × states.
            #[inline]
            pub fn output_jacobian(params: &#params, state: &::flop_runtime::SVector<f64, #n>) -> ::flop_runtime::SMatrix<f64, #k, #n> {
                #jacobian
            }
        }
    }

    /// `impl Outputs<N, K> for Name`.
    pub(super) fn trait_impl(&self, plant: &Ident, module: &Ident) -> TokenStream {
        let (n, k) = (&self.n, Literal::usize_unsuffixed(self.names.len()));
        let (names, states) = (&self.names, &self.states);
        quote! {
            #[automatically_derived]
            impl ::flop_runtime::Outputs<#n, #k> for #plant {
                const OUTPUT_NAMES: [&'static str; #k] = [#(#names),*];
                const OUTPUT_STATES: [bool; #n] = [#(#states),*];

                #[inline]
                fn output(&self, state: &::flop_runtime::SVector<f64, #n>) -> ::flop_runtime::SVector<f64, #k> {
                    #module::output(&self.params, state)
                }

                #[inline]
                fn output_jacobian(&self, state: &::flop_runtime::SVector<f64, #n>) -> ::flop_runtime::SMatrix<f64, #k, #n> {
                    #module::output_jacobian(&self.params, state)
                }
            }
        }
    }
}

/// The named indices of a plant's states and inputs: the structs `NameStates` and
/// `NameInputs` (in the plant's module, re-exported beside it) and the inherent
/// constants `Name::STATE` and `Name::INPUT` that hold them.
pub(super) struct IndexItems {
    /// `NameStates`.
    pub(super) states: Ident,
    /// `NameInputs`.
    pub(super) inputs: Ident,
    /// The two structs, public in the plant's module.
    pub(super) structs: TokenStream,
    /// `pub const STATE` and `pub const INPUT`, in the plant's inherent impl.
    pub(super) consts: TokenStream,
}

/// Each name once, with its index: the first of a name declared twice (an error, after
/// which the stub must still compile).
pub(super) fn unique_names(names: &[Ident]) -> Vec<(Literal, &Ident)> {
    let mut out: Vec<(Literal, &Ident)> = Vec::new();
    for (i, name) in names.iter().enumerate() {
        if !out.iter().any(|(_, n)| *n == name) {
            out.push((Literal::usize_unsuffixed(i), name));
        }
    }
    out
}

/// `NameStates`, `NameInputs`, `Name::STATE` and `Name::INPUT`: one `usize` field per
/// state (the actuator states among them) and per input, named as in the DSL, holding
/// its position in `STATE_NAMES` or `INPUT_NAMES`.
pub(super) fn index_items(model: &Model) -> IndexItems {
    let name = &model.name;
    let states = format_ident!("{}States", name);
    let inputs = format_ident!("{}Inputs", name);
    let lints: Vec<&syn::Attribute> = lint_attrs(model).collect();
    let one = |ty: &Ident, names: &[Ident], what: &str, vector: &str, list: &str| {
        let unique = unique_names(names);
        let fields = unique.iter().map(|(_, n)| n);
        let docs = unique
            .iter()
            .map(|(_, n)| format!(" The index of the {what} `{n}` in the {vector}."));
        let doc = format!(
            " The index of each {what} of `{name}` in its {vector} (`{name}::{list}`), in the order of `Plant::{list}_NAMES`."
        );
        let struct_item = quote! {
            #[doc = #doc]
            #[derive(Clone, Copy, Debug, PartialEq, Eq)]
            #(#lints)*
            pub struct #ty {
                #(#[doc = #docs] pub #fields: usize,)*
            }
        };
        let values = unique.iter().map(|(i, n)| quote!(#n: #i));
        (struct_item, quote!(#ty { #(#values),* }))
    };
    let (states_struct, states_value) =
        one(&states, &model.states, "state", "state vector", "STATE");
    let (inputs_struct, inputs_value) =
        one(&inputs, &model.inputs, "input", "input vector", "INPUT");
    let state_doc =
        " The index of each state in the state vector, by its name in the DSL (the actuator states too).";
    let input_doc =
        " The index of each input in the input vector, by its name in the DSL (an actuator's command too).";
    IndexItems {
        structs: quote! { #states_struct #inputs_struct },
        consts: quote! {
            #[doc = #state_doc]
            pub const STATE: #states = #states_value;
            #[doc = #input_doc]
            pub const INPUT: #inputs = #inputs_value;
        },
        states,
        inputs,
    }
}

/// The plant's lint attributes (`#[allow(non_snake_case)]` for a parameter `I`), for
/// the structs beside it.
pub(super) fn lint_attrs(model: &Model) -> impl Iterator<Item = &syn::Attribute> {
    model.attrs.iter().filter(|a| {
        ["allow", "warn", "deny", "forbid", "expect"]
            .iter()
            .any(|l| a.path().is_ident(l))
    })
}

/// The named penalty terms: their body, the inherent `penalty_terms` and names, and
/// the `Plant` items that expose them.
pub(super) struct PenaltyTerms {
    /// The plant's number of states.
    n: Literal,
    names: Vec<String>,
    docs: Vec<String>,
    body: TokenStream,
}

/// The items of the named penalty terms, or `None` when the plant names none.
pub(super) fn penalty_terms_items(model: &Model, plan: &BodyPlan) -> Option<PenaltyTerms> {
    if model.cost.penalty_terms.is_empty() {
        return None;
    }
    let mut body = Body::new(model, &plan.names);
    let (lets, exprs) = body.emit(&plan.roots);
    let names: Vec<String> = model
        .cost
        .penalty_terms
        .iter()
        .map(|(n, _)| n.to_string())
        .collect();
    let docs = names.iter().map(|n| format!(" - `{n}`")).collect();
    Some(PenaltyTerms {
        n: Literal::usize_unsuffixed(model.states.len()),
        names,
        docs,
        body: quote! { #lets [#(#exprs),*] },
    })
}

impl PenaltyTerms {
    pub(super) fn len(&self) -> Literal {
        Literal::usize_unsuffixed(self.names.len())
    }

    /// `pub fn penalty_terms(params, state) -> [f64; K]`, in the module.
    pub(super) fn body(&self, params: &Ident) -> TokenStream {
        let (k, n, body) = (self.len(), &self.n, &self.body);
        quote! {
            #[inline]
            pub fn penalty_terms(params: &#params, state: &::flop_runtime::SVector<f64, #n>) -> [f64; #k] {
                #body
            }
        }
    }

    /// The inherent `PENALTY_TERM_NAMES` and `penalty_terms`.
    pub(super) fn inherent(&self, module: &Ident) -> TokenStream {
        let (k, n, names) = (self.len(), &self.n, &self.names);
        let docs = doc_lines(&self.docs);
        quote! {
            /// The names of the named penalty terms (`penalty name = ..;`), in order:
            #docs
            pub const PENALTY_TERM_NAMES: [&'static str; #k] = [#(#names),*];

            /// Each named penalty term's value at `state`, in
            /// [`Self::PENALTY_TERM_NAMES`] order; their sum, with an unnamed
            /// `penalty`, is g(x).
            #[inline]
            pub fn penalty_terms(&self, state: &::flop_runtime::SVector<f64, #n>) -> [f64; #k] {
                #module::penalty_terms(&self.params, state)
            }
        }
    }

    /// `Plant::PENALTY_TERMS` and `Plant::penalty_term_values`.
    pub(super) fn trait_items(&self) -> TokenStream {
        let (n, names) = (&self.n, &self.names);
        quote! {
            const PENALTY_TERMS: &'static [&'static str] = &[#(#names),*];

            #[inline]
            fn penalty_term_values(&self, state: &::flop_runtime::SVector<f64, #n>, values: &mut [f64]) {
                for (slot, value) in values.iter_mut().zip(self.penalty_terms(state)) {
                    *slot = value;
                }
            }
        }
    }
}

/// The text of a `#[doc = ".."]` attribute.
pub(super) fn doc_text(attr: &syn::Attribute) -> Option<String> {
    match &attr.meta {
        syn::Meta::NameValue(nv) => match &nv.value {
            syn::Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Str(s),
                ..
            }) => Some(s.value()),
            _ => None,
        },
        _ => None,
    }
}

pub(super) fn doc_lines(lines: &[String]) -> TokenStream {
    let docs = lines.iter().map(|l| quote!(#[doc = #l]));
    quote!(#(#docs)*)
}
