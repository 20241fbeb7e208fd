//! Emission: straight-line Rust for every generated function of a plant.
//!
//! Each function evaluates a set of root nodes. Its body walks the cone of those
//! roots in id order (a topological order): leaves are loaded into locals named as in
//! the DSL, a node used more than once (or named by a user's `let`) becomes a named
//! `let`, everything else is inlined into its single parent. Parentheses follow the
//! tree exactly, so the emitted code evaluates the same floating-point operations in
//! the same order as the IR.
//!
//! By what it emits: `body.rs` one function's body (and the vectors and matrices it
//! returns); `fused.rs` the fused evaluations; `items.rs` the outputs, the named indices
//! and the named penalty terms; `params.rs` the parameters' struct and `PlantParams`;
//! `plain.rs` a shared block's helpers; this file the plant's struct, its module of
//! bodies, the table of its `Plant` methods and the names every expansion gives.

use proc_macro2::{Ident, Literal, TokenStream};
use quote::{format_ident, quote};

use crate::lower::Model;
use crate::names::module_name;
use crate::plan::Plan;

mod body;
mod fused;
mod items;
mod params;
mod plain;

use body::{matrix, render_const, scalar_fn, vector_fn};
use fused::fused_body;
use items::{doc_lines, doc_text, index_items, output_items, penalty_terms_items};
use params::params_impl;
pub use params::params_items;
pub use plain::{plain_function, plain_stub};

/// A constant square matrix: `from_diagonal` when it is diagonal, else row by row.
fn matrix_literal(m: &[Vec<f64>]) -> TokenStream {
    let n = Literal::usize_unsuffixed(m.len());
    let diagonal = m
        .iter()
        .enumerate()
        .all(|(i, row)| row.iter().enumerate().all(|(j, &v)| i == j || v == 0.0));
    if diagonal {
        let d = m.iter().enumerate().map(|(i, row)| render_const(row[i]).0);
        return quote!(::flop_runtime::SMatrix::<f64, #n, #n>::from_diagonal(&::flop_runtime::SVector::<f64, #n>::from([#(#d),*])));
    }
    let rows = m.iter().map(|row| {
        let r = row.iter().map(|&v| render_const(v).0);
        quote!([#(#r),*])
    });
    quote!(::flop_runtime::SMatrix::<f64, #n, #n>::from_row_slice([#(#rows),*].as_flattened()))
}

/// The generated plant items: params struct, plant struct and its `Plant` impl.
pub fn emit(model: &Model, plan: &Plan) -> TokenStream {
    let (nn, mm) = (model.states.len(), model.inputs.len());
    let dynamics = vector_fn(model, &plan.dynamics, nn);
    let phi = vector_fn(model, &plan.drift, nn);
    let offset = vector_fn(model, &plan.offset, nn);
    let h = matrix(model, &plan.input_matrix, nn, mm);
    let phi_jac = matrix(model, &plan.drift_jacobian, nn, nn);
    let hu_jac = matrix(model, &plan.input_jacobian, nn, nn);
    let penalty = scalar_fn(model, &plan.penalty);
    let gamma = vector_fn(model, &plan.penalty_gradient, nn);
    let terms = penalty_terms_items(model, &plan.penalty_terms);
    let gu = scalar_fn(model, &plan.input_penalty);
    let gu_grad = vector_fn(model, &plan.input_penalty_gradient, mm);
    let gu_hess = matrix(model, &plan.input_penalty_hessian, mm, mm);

    // The fused evaluations: one body each, all temporaries shared. With
    // ∂(h u)/∂x ≡ 0 (a constant h) the re-linearised evaluation is the fused one: no
    // second body.
    let fused = fused_body(model, &plan.fused);
    let relinearised = match &plan.relinearised {
        None => quote! {
            let _ = input;
            fused(params, state)
        },
        Some(body) => fused_body(model, body),
    };

    let n = Literal::usize_unsuffixed(nn);
    let m = Literal::usize_unsuffixed(mm);
    let name = &model.name;
    let vis = &model.vis;
    let attrs = &model.attrs;
    let params_struct = params_items(model);
    let params_name = format_ident!("{}Params", name);
    let plant_name = name.to_string();
    let state_names = model.states.iter().map(|s| s.to_string());
    let input_names = model.inputs.iter().map(|s| s.to_string());
    let angle_states = &model.angle_states;
    // Only a plant that declares a disturbance overrides the trait's default (none).
    let disturbance_states = &model.disturbance_states;
    let disturbances = disturbance_states.iter().any(|&d| d).then(|| {
        quote! { const DISTURBANCE_STATES: [bool; #n] = [#(#disturbance_states),*]; }
    });

    let mut equations: Vec<String> = vec![" Dynamics, as written:".into(), String::new()];
    equations.extend(model.equations.iter().map(|e| format!(" - `{e}`")));
    let equations_doc = doc_lines(&equations);
    // The doc comments of states and inputs, as a list in the plant's docs.
    let mut named: Vec<String> = Vec::new();
    for (name, attrs) in &model.name_docs {
        let text: Vec<String> = attrs.iter().filter_map(doc_text).collect();
        named.push(format!(" - `{name}`: {}", text.join(" ").trim()));
    }
    if !named.is_empty() {
        named.splice(
            0..0,
            [String::new(), " States and inputs:".into(), String::new()],
        );
    }
    let names_doc = doc_lines(&named);

    let structured_solve = crate::solve::emit_shifted(&plan.shifted_solve);

    let weighted_solve = crate::solve::emit_weighted(&plan.weighted_solve);
    let input_rows = &plan.input_rows;
    let has_gu = plan.has_input_penalty;
    let target = model.cost.target.iter().map(|&v| render_const(v).0);
    let q = matrix_literal(&model.cost.q);
    let s = matrix_literal(&model.cost.s);
    let r = matrix_literal(&model.cost.r);
    let dtau = render_const(model.cost.dtau).0;
    let penalty_doc = match &model.cost.penalty_text {
        Some(t) => format!(" g(x) = `{t}`."),
        None => " g(x) = 0: the plant declares no `penalty`.".into(),
    };
    let params_impl = params_impl(model);
    let input_penalty_doc = match &model.cost.input_penalty_text {
        Some(t) => format!(" g(u) = `{t}`."),
        None => " g(u) = 0: the plant declares no `input_penalty`.".into(),
    };

    let vector = |k: &Literal| quote!(::flop_runtime::SVector<f64, #k>);
    let matrix = |r: &Literal, c: &Literal| quote!(::flop_runtime::SMatrix<f64, #r, #c>);
    let (x, u) = (vector(&n), vector(&m));
    let fused_ty = quote!(::flop_runtime::FusedEval<#n, #m>);
    let solved = quote!((#x, ::flop_runtime::Pivots));
    let square = matrix(&n, &n);
    let no_doc = quote!();
    let table: Vec<Method> = vec![
        Method::new(
            "dynamics",
            equations_doc.clone(),
            vec![("state", quote!(&#x)), ("input", quote!(&#u))],
            x.clone(),
            dynamics,
        ),
        Method::new(
            "drift",
            no_doc.clone(),
            vec![("state", quote!(&#x))],
            x.clone(),
            phi,
        ),
        Method::new(
            "input_matrix",
            no_doc.clone(),
            vec![("state", quote!(&#x))],
            matrix(&n, &m),
            h,
        ),
        Method::new("offset", no_doc.clone(), vec![], x.clone(), offset),
        Method::new(
            "drift_jacobian",
            no_doc.clone(),
            vec![("state", quote!(&#x))],
            matrix(&n, &n),
            phi_jac,
        ),
        Method::new(
            "input_jacobian",
            no_doc.clone(),
            vec![("state", quote!(&#x)), ("input", quote!(&#u))],
            matrix(&n, &n),
            hu_jac,
        ),
        Method::new(
            "penalty",
            quote!(#[doc = #penalty_doc]),
            vec![("state", quote!(&#x))],
            quote!(f64),
            penalty,
        ),
        Method::new(
            "penalty_gradient",
            no_doc.clone(),
            vec![("state", quote!(&#x))],
            x.clone(),
            gamma,
        ),
        Method::new(
            "input_penalty",
            quote!(#[doc = #input_penalty_doc]),
            vec![("input", quote!(&#u))],
            quote!(f64),
            gu,
        ),
        Method::new(
            "input_penalty_gradient",
            no_doc.clone(),
            vec![("input", quote!(&#u))],
            u.clone(),
            gu_grad,
        ),
        Method::new(
            "input_penalty_hessian",
            no_doc.clone(),
            vec![("input", quote!(&#u))],
            matrix(&m, &m),
            gu_hess,
        ),
        Method::new(
            "fused",
            no_doc.clone(),
            vec![("state", quote!(&#x))],
            fused_ty.clone(),
            fused,
        ),
        Method::new(
            "fused_relinearised",
            no_doc.clone(),
            vec![("state", quote!(&#x)), ("input", quote!(&#u))],
            fused_ty,
            relinearised,
        ),
        Method::new(
            "solve_shifted_transpose",
            quote! {
                /// (Φ̃ᵀ + g I) λ = rhs by an elimination planned for this plant's sparsity,
                /// without pivoting; returns λ, the smallest |pivot| and the size of the terms.
            },
            vec![
                ("phi", quote!(&#square)),
                ("shift", quote!(::flop_runtime::Shift)),
                ("rhs", quote!(&#x)),
            ],
            solved.clone(),
            structured_solve,
        ),
        Method::new(
            "solve_weighted_system",
            quote! {
                /// M λ = rhs for the S-weighted law's M = Φ̃ᵀ(I − S B R₁⁻¹Bᵀ) + g I, by an
                /// elimination planned for the pattern any S and R give this plant's Φ̃ and h;
                /// without pivoting, returns λ, the smallest |pivot| and the size of the terms.
            },
            vec![("system", quote!(&#square)), ("rhs", quote!(&#x))],
            solved,
            weighted_solve,
        ),
    ];
    let module = module_name(name);
    // The bodies live in a module of their own: their locals are named as in the DSL,
    // and no item of the surrounding code (a `const` named like a state) is in scope
    // there to collide with them.
    let module_doc = format!(
        " The bodies of `{name}`'s functions and its parameters, in a module where no name of the surrounding code can collide with their locals."
    );
    let indices = index_items(model);
    let index_structs = &indices.structs;
    let index_consts = &indices.consts;
    let (states_name, inputs_name) = (&indices.states, &indices.inputs);
    let bodies = table.iter().map(|f| f.body(&params_name));
    let methods = table.iter().map(|f| f.method(&module));
    let (terms_body, terms_inherent, terms_trait) = match terms {
        None => (quote!(), quote!(), quote!()),
        Some(t) => (t.body(&params_name), t.inherent(&module), t.trait_items()),
    };
    let (outputs_body, outputs_impl) = match output_items(model, plan) {
        None => (quote!(), quote!()),
        Some(o) => (o.bodies(&params_name), o.trait_impl(name, &module)),
    };

    quote! {
        #(#attrs)*
        #[doc = ""]
        #equations_doc
        #names_doc
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        #vis struct #name {
            /// The plant's parameters: runtime values, never differentiated.
            pub params: #params_name,
        }

        impl #name {
            /// A plant with the given parameters.
            pub const fn new(params: #params_name) -> Self {
                Self { params }
            }
            #index_consts
            #terms_inherent
        }

        #[doc = #module_doc]
        #[allow(unused_variables, non_snake_case, clippy::all)]
        mod #module {
            // `x.sin()` and friends: `f64`'s own methods with `std`, this trait's without.
            #[allow(unused_imports)]
            use ::flop_runtime::math::Real as _;

            #params_struct
            #index_structs

            #(#bodies)*
            #terms_body
            #outputs_body
        }

        #vis use #module::#params_name;
        #vis use #module::{#states_name, #inputs_name};

        #[automatically_derived]
        #[allow(unused_variables, clippy::all)]
        impl ::flop_runtime::Plant<#n, #m> for #name {
            const NAME: &'static str = #plant_name;
            const STATE_NAMES: [&'static str; #n] = [#(#state_names),*];
            const INPUT_NAMES: [&'static str; #m] = [#(#input_names),*];
            const ANGLE_STATES: [bool; #n] = [#(#angle_states),*];
            #disturbances
            const HAS_INPUT_PENALTY: bool = #has_gu;
            const INPUT_ROWS: [bool; #n] = [#(#input_rows),*];
            const STRUCTURED_SOLVE: bool = true;
            #terms_trait

            #[inline]
            fn default_cost() -> ::flop_runtime::CostSpec<#n, #m> {
                ::flop_runtime::CostSpec {
                    target: ::flop_runtime::SVector::<f64, #n>::from([#(#target),*]),
                    q: #q,
                    s: #s,
                    r: #r,
                    dtau: #dtau,
                }
            }

            #(#methods)*
        }

        #params_impl
        #outputs_impl
    }
}

/// One generated function: a body in the plant's module, taking the parameters, and
/// the `Plant` method that calls it.
struct Method {
    name: Ident,
    docs: TokenStream,
    args: Vec<(Ident, TokenStream)>,
    ret: TokenStream,
    body: TokenStream,
}

impl Method {
    fn new(
        name: &str,
        docs: TokenStream,
        args: Vec<(&str, TokenStream)>,
        ret: TokenStream,
        body: TokenStream,
    ) -> Self {
        Method {
            name: format_ident!("{}", name),
            docs,
            args: args
                .into_iter()
                .map(|(a, t)| (format_ident!("{}", a), t))
                .collect(),
            ret,
            body,
        }
    }

    /// `pub fn name(params: &NameParams, args..) -> ret { body }`, in the module.
    fn body(&self, params: &Ident) -> TokenStream {
        let Method {
            name,
            docs,
            args,
            ret,
            body,
        } = self;
        let args = args.iter().map(|(a, t)| quote!(#a: #t));
        quote! {
            #docs
            #[inline]
            pub fn #name(params: &#params, #(#args),*) -> #ret {
                #body
            }
        }
    }

    /// `fn name(&self, args..) -> ret { module::name(&self.params, args..) }`.
    fn method(&self, module: &Ident) -> TokenStream {
        let Method {
            name,
            docs,
            args,
            ret,
            ..
        } = self;
        let names = args.iter().map(|(a, _)| a);
        let args = args.iter().map(|(a, t)| quote!(#a: #t));
        quote! {
            #docs
            #[inline]
            fn #name(&self, #(#args),*) -> #ret {
                #module::#name(&self.params, #(#names),*)
            }
        }
    }
}
