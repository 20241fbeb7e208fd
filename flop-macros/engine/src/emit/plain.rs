//! A shared block's helpers as plain Rust functions (and their stubs after an error).

use std::collections::HashMap;

use proc_macro2::{Ident, TokenStream};
use quote::{format_ident, quote};

use super::body::Body;
use crate::graph::{Id, Var};
use crate::lower::Model;

/// A shared helper as a plain Rust function, `pub fn name(a: f64, ..) -> f64` (or a
/// tuple of f64s): the body of `roots`, with the model's parameters as its arguments.
pub fn plain_function(model: &Model, roots: &[Id], docs: &[syn::Attribute]) -> TokenStream {
    let names = HashMap::new();
    let mut body = Body::new(model, &names);
    body.plain = true;
    let args: Vec<Ident> = (0..model.params.len())
        .map(|i| format_ident!("{}", body.var_name(Var::Param(i))))
        .collect();
    let (lets, exprs) = body.emit(roots);
    let name = &model.name;
    let (ret, value) = if exprs.len() == 1 {
        (quote!(f64), quote!(#(#exprs)*))
    } else {
        let tys = exprs.iter().map(|_| quote!(f64));
        (quote!((#(#tys),*)), quote!((#(#exprs),*)))
    };
    quote! {
        #(#docs)*
        #[inline]
        #[allow(clippy::all, non_snake_case, unused_parens, unused_variables)]
        pub fn #name(#(#args: f64),*) -> #ret {
            #lets
            #value
        }
    }
}

/// The stub of a shared helper whose body has errors: its signature, returning zeros,
/// so that the user's calls raise no follow-on errors.
pub fn plain_stub(name: &Ident, arity: usize, results: usize) -> TokenStream {
    let args = (0..arity).map(|i| format_ident!("_a{}", i));
    let (ret, value) = if results == 1 {
        (quote!(f64), quote!(0.0))
    } else {
        let tys = (0..results).map(|_| quote!(f64));
        let zeros = (0..results).map(|_| quote!(0.0));
        (quote!((#(#tys),*)), quote!((#(#zeros),*)))
    };
    quote! {
        #[allow(non_snake_case)]
        pub fn #name(#(#args: f64),*) -> #ret { #value }
    }
}
