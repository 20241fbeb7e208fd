//! The parameters: the struct `NameParams` (each field documented, with its default)
//! and the `PlantParams` implementation.

use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};

use super::body::render_const;
use super::items::lint_attrs;
use crate::lower::Model;

/// The `PlantParams` impl: the parameters by name and index, and which of them the
/// dynamics read (a controller refreshes what it caches only when one of those changes).
pub(super) fn params_impl(model: &Model) -> TokenStream {
    let name = &model.name;
    let params_name = format_ident!("{}Params", name);
    let in_dynamics = model
        .f
        .iter()
        .fold(0u128, |acc, &id| acc | model.graph.deps(id).params);
    let params = unique_params(model);
    let index_of = |name: &Ident| {
        model
            .params
            .iter()
            .position(|(n, _)| n == name)
            .unwrap_or(0)
    };
    let names = params.iter().map(|(n, _, _)| n.to_string());
    let reads = params
        .iter()
        .map(|(n, _, _)| in_dynamics & (1u128 << index_of(n)) != 0);
    let fields: Vec<&Ident> = params.iter().map(|&(n, _, _)| n).collect();
    let index: Vec<Literal> = (0..fields.len()).map(Literal::usize_unsuffixed).collect();
    quote! {
        #[automatically_derived]
        #[allow(unused_variables, clippy::all)]
        impl ::flop_runtime::PlantParams for #name {
            type Params = #params_name;
            const PARAM_NAMES: &'static [&'static str] = &[#(#names),*];
            const PARAM_IN_DYNAMICS: &'static [bool] = &[#(#reads),*];
            #[inline]
            fn params(&self) -> &Self::Params {
                &self.params
            }
            #[inline]
            fn params_mut(&mut self) -> &mut Self::Params {
                &mut self.params
            }
            fn param(params: &Self::Params, index: usize) -> ::core::option::Option<f64> {
                match index {
                    #(#index => ::core::option::Option::Some(params.#fields),)*
                    _ => ::core::option::Option::None,
                }
            }
            fn param_mut(params: &mut Self::Params, index: usize) -> ::core::option::Option<&mut f64> {
                match index {
                    #(#index => ::core::option::Option::Some(&mut params.#fields),)*
                    _ => ::core::option::Option::None,
                }
            }
        }
    }
}

/// Each parameter once (after a duplicate declaration, which is an error, the stub
/// must still compile), with its default and doc comments.
pub(super) fn unique_params(model: &Model) -> Vec<(&Ident, f64, &[syn::Attribute])> {
    let mut out: Vec<(&Ident, f64, &[syn::Attribute])> = Vec::new();
    for (i, (name, v)) in model.params.iter().enumerate() {
        if !out.iter().any(|(n, _, _)| *n == name) {
            let docs = model.param_docs.get(i).map_or(&[][..], Vec::as_slice);
            out.push((name, *v, docs));
        }
    }
    out
}

/// The parameter struct, public in the plant's module and re-exported beside the
/// plant with the plant's visibility.
pub fn params_items(model: &Model) -> TokenStream {
    let params_name = format_ident!("{}Params", model.name);
    let params = unique_params(model);
    let fields = params.iter().map(|&(n, _, _)| n);
    let defaults = params.iter().map(|&(n, v, _)| {
        let v = render_const(v).0;
        quote!(#n: #v)
    });
    // The user's doc comment, then the default.
    let docs = params.iter().map(|&(n, v, user)| {
        let default = if user.is_empty() {
            format!(" `{n}`, default {v}.")
        } else {
            format!(" Default {v}.")
        };
        let blank = (!user.is_empty()).then(|| quote!(#[doc = ""]));
        quote!(#(#user)* #blank #[doc = #default])
    });
    let doc = format!(
        " Parameters of `{}`, with the defaults declared in `params`.",
        model.name
    );
    // The plant's lint attributes (`#[allow(non_snake_case)]` for a parameter `I`)
    // reach the parameter struct too.
    let lints = lint_attrs(model);
    quote! {
        #[doc = #doc]
        #[derive(Clone, Copy, Debug, PartialEq)]
        #(#lints)*
        pub struct #params_name {
            #(#docs pub #fields: f64,)*
        }

        impl ::core::default::Default for #params_name {
            fn default() -> Self {
                Self { #(#defaults),* }
            }
        }
    }
}
