//! Emission: straight-line Rust for every generated function of a plant.
//!
//! Each function evaluates a set of root nodes. Its body walks the cone of those
//! roots in id order (a topological order): leaves are loaded into locals named as in
//! the DSL, a node used more than once (or named by a user's `let`) becomes a named
//! `let`, everything else is inlined into its single parent. Parentheses follow the
//! tree exactly, so the emitted code evaluates the same floating-point operations in
//! the same order as the IR.

use std::collections::{HashMap, HashSet};

use proc_macro2::{Ident, Literal, Punct, Spacing, TokenStream};
use quote::{format_ident, quote};

use crate::graph::{Cmp, Id, Node, Var};
use crate::lower::Model;
use crate::ops::{Form, Prec};
use crate::plan::{BodyPlan, Plan};

/// The deepest an emitted expression nests, in operators, before an inner part is
/// named by a `let`: deep enough for any expression a person writes (the models' run
/// to 9), shallow enough that rustc never recurses deeply on generated code.
const MAX_INLINE_DEPTH: usize = 32;

/// Names a local may not take: the generated functions' own arguments and results, and
/// the values of Rust's prelude (`let None = ..` would be a pattern, not a binding).
/// A declared name among them gets `_` appended; a temporary a number.
const INTERNAL: &[&str] = &[
    "state",
    "input",
    "params",
    "out",
    "phi_jacobian",
    "input_matrix",
    "self",
    "Self",
    "None",
    "Some",
    "Ok",
    "Err",
];

/// One function body being emitted.
struct Body<'a> {
    model: &'a Model,
    /// Names the plan gave to nodes of this body, beside the model's hints.
    plan_names: &'a HashMap<Id, String>,
    /// The local variable of each declared name: the name itself, or with `_`
    /// appended when it is one of the generated code's own names.
    locals: HashMap<Var, String>,
    /// The locals' names, for the search of free names.
    local_names: HashSet<String>,
    /// Names a temporary must not take: the generated code's own, the locals, and the
    /// user's `let` names.
    reserved: HashSet<String>,
    names: HashMap<Id, Ident>,
    /// The rendering of each inlined node not yet taken by its parent.
    inline: HashMap<Id, (TokenStream, Prec)>,
    used: HashSet<String>,
    counter: usize,
    /// Whether the parameters are the function's own arguments (a shared helper's
    /// plain Rust function), used by name rather than loaded from `params`.
    plain: bool,
}

impl<'a> Body<'a> {
    fn new(model: &'a Model, plan_names: &'a HashMap<Id, String>) -> Self {
        let declared: HashSet<String> = model
            .states
            .iter()
            .chain(&model.inputs)
            .chain(model.params.iter().map(|(n, _)| n))
            .map(|n| n.to_string())
            .collect();
        let vars = (0..model.params.len())
            .map(Var::Param)
            .chain((0..model.states.len()).map(Var::State))
            .chain((0..model.inputs.len()).map(Var::Input));
        let mut locals = HashMap::new();
        for v in vars {
            let raw = match v {
                Var::State(i) => model.states[i].to_string(),
                Var::Input(i) => model.inputs[i].to_string(),
                Var::Param(i) => model.params[i].0.to_string(),
            };
            let mut name = raw.clone();
            while INTERNAL.contains(&name.as_str()) || (name != raw && declared.contains(&name)) {
                name.push('_');
            }
            locals.insert(v, name);
        }
        let local_names: HashSet<String> = locals.values().cloned().collect();
        let mut reserved: HashSet<String> = INTERNAL.iter().map(|s| s.to_string()).collect();
        reserved.extend(local_names.iter().cloned());
        reserved.extend(model.hints.values().cloned());
        reserved.extend(plan_names.values().cloned());
        Body {
            model,
            plan_names,
            locals,
            local_names,
            reserved,
            names: HashMap::new(),
            inline: HashMap::new(),
            used: HashSet::new(),
            counter: 0,
            plain: false,
        }
    }

    /// A name for a new temporary: the user's hint when it is free, else a numbered one.
    fn fresh(&mut self, hint: Option<&str>) -> Ident {
        let locals = &self.local_names;
        let free = |c: &str, used: &HashSet<String>| {
            !used.contains(c) && !INTERNAL.contains(&c) && !locals.contains(c)
        };
        let chosen = match hint {
            Some(h) if free(h, &self.used) => h.to_string(),
            Some(h) => (2..)
                .map(|k| format!("{h}_{k}"))
                .find(|c| free(c, &self.used) && !self.reserved.contains(c))
                .expect("an unbounded search finds a free name"),
            None => loop {
                self.counter += 1;
                let c = format!("t{}", self.counter);
                if free(&c, &self.used) && !self.reserved.contains(&c) {
                    break c;
                }
            },
        };
        self.used.insert(chosen.clone());
        format_ident!("{}", chosen)
    }

    fn var_name(&self, v: Var) -> String {
        self.locals[&v].clone()
    }

    /// The name the user or the plan gave `id`, if any.
    fn hint(&self, id: Id) -> Option<&String> {
        self.model
            .hints
            .get(&id)
            .or_else(|| self.plan_names.get(&id))
    }

    /// The `let` statements computing every shared node of `roots`, and one expression
    /// per root.
    ///
    /// Iterative, in id order (children first): a node that is inlined is rendered
    /// once, into its single parent, so the work is linear in the size of the code,
    /// and no expression nests deeper than [`MAX_INLINE_DEPTH`] operators (a deeper one
    /// is named by a `let`), so neither this nor rustc recurses deeply on a long sum.
    fn emit(&mut self, roots: &[Id]) -> (TokenStream, Vec<TokenStream>) {
        let g = &self.model.graph;
        let cone = g.cone(roots);
        let mut uses: HashMap<Id, usize> = HashMap::new();
        for &id in &cone {
            for c in g.node(id).children() {
                *uses.entry(c).or_default() += 1;
            }
        }
        for r in roots {
            *uses.entry(*r).or_default() += 1;
        }
        let mut depth: HashMap<Id, usize> = HashMap::new();
        let lets = match guard_groups(g, roots, &cone) {
            None => self.emit_nodes(&cone, &uses, &mut depth),
            Some(layout) => self.emit_guarded(layout, &uses, &mut depth),
        };
        let exprs = roots.iter().map(|&r| self.render(r).0).collect();
        (let_statements(lets), exprs)
    }

    /// The body of a cone with guarded penalty terms ([`Node::Guard`]): first what no
    /// guard reaches, then one block per weight, `let (a, b) = if w != 0.0 { .. } else
    /// { (0.0, 0.0) };`, computing every node only that weight's terms need, then the
    /// rest (the sums the guarded values enter).
    fn emit_guarded(
        &mut self,
        layout: GuardLayout,
        uses: &HashMap<Id, usize>,
        depth: &mut HashMap<Id, usize>,
    ) -> Vec<(TokenStream, TokenStream)> {
        let mut lets = self.emit_nodes(&layout.before, uses, depth);
        for group in &layout.groups {
            let inner = self.emit_nodes(&group.inner, uses, depth);
            let weight = self.render(group.weight).0;
            let mut names = Vec::new();
            let mut values = Vec::new();
            for &guard in &group.guards {
                let Node::Guard { term, .. } = self.model.graph.node(guard) else {
                    continue;
                };
                let term = self.at_least(term, Prec::Product.tighter());
                values.push(quote!(#weight * #term));
                let hint = self.hint(guard).cloned();
                let name = self.fresh(hint.as_deref());
                names.push(name.clone());
                self.names.insert(guard, name);
            }
            let zeros = names.iter().map(|_| quote!(0.0));
            let inner = let_statements(inner);
            lets.push((
                quote!((#(#names,)*)),
                quote! {
                    if #weight != 0.0 {
                        #inner
                        (#(#values,)*)
                    } else {
                        (#(#zeros,)*)
                    }
                },
            ));
        }
        lets.extend(self.emit_nodes(&layout.after, uses, depth));
        lets
    }

    /// The `let`s of `nodes` (in id order) that are materialised; the others are
    /// rendered for their single parent.
    fn emit_nodes(
        &mut self,
        nodes: &[Id],
        uses: &HashMap<Id, usize>,
        depth: &mut HashMap<Id, usize>,
    ) -> Vec<(TokenStream, TokenStream)> {
        let g = &self.model.graph;
        let mut lets = Vec::new();
        for &id in nodes {
            let node = g.node(id);
            let shared = uses.get(&id).copied().unwrap_or(0) > 1;
            let mut materialise = match node {
                Node::Const(_) => continue,
                Node::Var(_) | Node::Select { .. } | Node::Guard { .. } => true,
                _ => shared || self.hint(id).is_some(),
            };
            let inline_depth = 1 + node
                .children()
                .iter()
                .map(|c| depth.get(c).copied().unwrap_or(0))
                .max()
                .unwrap_or(0);
            materialise |= inline_depth > MAX_INLINE_DEPTH;
            let (name, value) = match node {
                Node::Var(v @ Var::Param(_)) if self.plain => {
                    let name = format_ident!("{}", self.var_name(v));
                    self.names.insert(id, name);
                    continue;
                }
                Node::Var(v) => {
                    let name = format_ident!("{}", self.var_name(v));
                    let value = match v {
                        Var::State(i) => {
                            let i = Literal::usize_unsuffixed(i);
                            quote!(state[#i])
                        }
                        Var::Input(i) => {
                            let i = Literal::usize_unsuffixed(i);
                            quote!(input[#i])
                        }
                        Var::Param(i) => {
                            let field = &self.model.params[i].0;
                            quote!(params.#field)
                        }
                    };
                    (name, value)
                }
                _ if !materialise => {
                    let rendered = self.render_node(node);
                    self.inline.insert(id, rendered);
                    depth.insert(id, inline_depth);
                    continue;
                }
                _ => {
                    let hint = self.hint(id).cloned();
                    let name = self.fresh(hint.as_deref());
                    let value = self.render_node(node).0;
                    (name, value)
                }
            };
            lets.push((quote!(#name), value));
            self.names.insert(id, name);
        }
        lets
    }

    /// Renders a reference to `id`: its name if it has one, a constant, or the
    /// expression rendered for its single use.
    fn render(&mut self, id: Id) -> (TokenStream, Prec) {
        if let Some(name) = self.names.get(&id) {
            return (quote!(#name), Prec::Atom);
        }
        if let Some(rendered) = self.inline.remove(&id) {
            return rendered;
        }
        // Constants (rendered at each use), and, by construction never, a node not
        // rendered yet.
        let node = self.model.graph.node(id);
        self.render_node(node)
    }

    fn at_least(&mut self, id: Id, min: Prec) -> TokenStream {
        let (t, p) = self.render(id);
        if p >= min {
            t
        } else {
            quote!((#t))
        }
    }

    fn render_node(&mut self, node: Node) -> (TokenStream, Prec) {
        match node {
            Node::Const(bits) => render_const(f64::from_bits(bits)),
            Node::Var(v) => {
                let name = format_ident!("{}", self.var_name(v));
                (quote!(#name), Prec::Atom)
            }
            Node::Unary(op, a) => {
                let rule = op.rule();
                match rule.form {
                    Form::Prefix(c) => {
                        let a = self.at_least(a, Prec::Prefix);
                        let c = Punct::new(c, Spacing::Alone);
                        (quote!(#c #a), Prec::Prefix)
                    }
                    _ => {
                        let a = self.at_least(a, Prec::Atom);
                        let f = format_ident!("{}", rule.name);
                        (quote!(#a.#f()), Prec::Atom)
                    }
                }
            }
            Node::Binary(op, a, b) => {
                let rule = op.rule();
                match rule.form {
                    // A prefix right operand of `*` or `/` needs no parentheses: `a * -b`
                    // and `a / -b * c` parse as the tree says, because unary minus binds
                    // tighter than `*`.
                    Form::Infix(c, prec) => {
                        let l = self.at_least(a, prec);
                        let r = self.at_least(b, prec.tighter());
                        let c = Punct::new(c, Spacing::Alone);
                        (quote!(#l #c #r), prec)
                    }
                    _ => {
                        let l = self.at_least(a, Prec::Atom);
                        let r = self.render(b).0;
                        let f = format_ident!("{}", rule.name);
                        (quote!(#l.#f(#r)), Prec::Atom)
                    }
                }
            }
            Node::Powi(a, n) => {
                let l = self.at_least(a, Prec::Atom);
                let n = Literal::i32_unsuffixed(n);
                (quote!(#l.powi(#n)), Prec::Atom)
            }
            Node::Select {
                cmp,
                lhs,
                rhs,
                then,
                otherwise,
            } => {
                let l = self.at_least(lhs, Prec::Sum);
                let r = self.at_least(rhs, Prec::Sum);
                let op = match cmp {
                    Cmp::Lt => quote!(<),
                    Cmp::Le => quote!(<=),
                    Cmp::Gt => quote!(>),
                    Cmp::Ge => quote!(>=),
                };
                let t = self.render(then).0;
                let o = self.render(otherwise).0;
                (quote!(if #l #op #r { #t } else { #o }), Prec::Atom)
            }
            // A guard outside the grouped layout of `emit_guarded` (never, by
            // construction): the same value, its term evaluated in its branch.
            Node::Guard { weight, term } => {
                let w = self.at_least(weight, Prec::Atom);
                let t = self.at_least(term, Prec::Product.tighter());
                (quote!(if #w != 0.0 { #w * #t } else { 0.0 }), Prec::Atom)
            }
        }
    }
}

/// Where the nodes of a body with guarded terms go: before the guard blocks, in one
/// block per weight, or after them.
struct GuardLayout {
    before: Vec<Id>,
    groups: Vec<GuardGroup>,
    after: Vec<Id>,
}

/// The guards of one weight and the nodes only their terms need.
struct GuardGroup {
    weight: Id,
    guards: Vec<Id>,
    inner: Vec<Id>,
}

/// The layout of a cone holding guards, or `None` when it holds none. A node belongs
/// to a weight's block when only that weight's terms reach it; whatever the roots
/// reach otherwise, or two weights' terms share, is computed before the blocks (or
/// after them, when it uses a guarded value).
fn guard_groups(g: &crate::graph::Graph, roots: &[Id], cone: &[Id]) -> Option<GuardLayout> {
    let guards: Vec<Id> = cone
        .iter()
        .copied()
        .filter(|&id| matches!(g.node(id), Node::Guard { .. }))
        .collect();
    if guards.is_empty() {
        return None;
    }
    // What the roots reach without entering a guard's term.
    let mut outside: HashSet<Id> = HashSet::new();
    let mut stack: Vec<Id> = roots.to_vec();
    while let Some(id) = stack.pop() {
        if !outside.insert(id) {
            continue;
        }
        match g.node(id) {
            Node::Guard { weight, .. } => stack.push(weight),
            node => stack.extend(node.children()),
        }
    }
    // The guards by weight, in order of first appearance.
    let mut groups: Vec<GuardGroup> = Vec::new();
    for &id in &guards {
        let Node::Guard { weight, .. } = g.node(id) else {
            continue;
        };
        match groups.iter_mut().find(|gr| gr.weight == weight) {
            Some(gr) => gr.guards.push(id),
            None => groups.push(GuardGroup {
                weight,
                guards: vec![id],
                inner: Vec::new(),
            }),
        }
    }
    // Each node of the terms' cones, with the groups that reach it.
    let mut owner: HashMap<Id, Option<usize>> = HashMap::new();
    for (k, gr) in groups.iter().enumerate() {
        let terms: Vec<Id> = gr
            .guards
            .iter()
            .filter_map(|&id| match g.node(id) {
                Node::Guard { term, .. } => Some(term),
                _ => None,
            })
            .collect();
        for id in g.cone(&terms) {
            owner
                .entry(id)
                .and_modify(|o| {
                    if *o != Some(k) {
                        *o = None;
                    }
                })
                .or_insert(Some(k));
        }
    }
    let mut uses_guard: HashSet<Id> = HashSet::new();
    let (mut before, mut after) = (Vec::new(), Vec::new());
    for &id in cone {
        let node = g.node(id);
        if matches!(node, Node::Guard { .. }) {
            uses_guard.insert(id);
            continue;
        }
        if node.children().iter().any(|c| uses_guard.contains(c)) {
            uses_guard.insert(id);
            after.push(id);
            continue;
        }
        match owner.get(&id) {
            Some(Some(k)) if !outside.contains(&id) => groups[*k].inner.push(id),
            _ => before.push(id),
        }
    }
    Some(GuardLayout {
        before,
        groups,
        after,
    })
}

fn render_const(v: f64) -> (TokenStream, Prec) {
    if !v.is_finite() {
        // Unreachable by construction (constants are folded only when finite); kept
        // total so that emission can never panic.
        return (quote!(::core::f64::NAN), Prec::Atom);
    }
    let magnitude = v.abs();
    let lit = if magnitude == std::f64::consts::PI {
        quote!(::core::f64::consts::PI)
    } else if magnitude == std::f64::consts::E {
        quote!(::core::f64::consts::E)
    } else {
        let l = Literal::f64_unsuffixed(magnitude);
        quote!(#l)
    };
    if v < 0.0 {
        (quote!(-#lit), Prec::Prefix)
    } else {
        (lit, Prec::Atom)
    }
}

/// Row and column of entry `k` of a row-major matrix with `cols` columns, as literals.
fn index_pair(k: usize, cols: usize) -> (Literal, Literal) {
    (
        Literal::usize_unsuffixed(k / cols),
        Literal::usize_unsuffixed(k % cols),
    )
}

/// The `let` statements of a body. Each `let` opens a scope nested in the one before,
/// and LLVM's debug info walks those scopes recursively (a body of about 4,000 `let`s
/// overflows the compiler's stack in a debug build): a body of more than
/// [`FLAT_LETS`] is written as groups of `let (a, b, ..) = { let a = ..; .. (a, b, ..) };`,
/// which nest [`GROUP`] deep inside and one level per group outside.
fn let_statements(lets: Vec<(TokenStream, TokenStream)>) -> TokenStream {
    let flat = |lets: &[(TokenStream, TokenStream)]| {
        let statements = lets.iter().map(|(name, value)| quote!(let #name = #value;));
        quote!(#(#statements)*)
    };
    if lets.len() <= FLAT_LETS {
        return flat(&lets);
    }
    let groups = lets.chunks(GROUP).map(|group| {
        let names: Vec<&TokenStream> = group.iter().map(|(name, _)| name).collect();
        let body = flat(group);
        quote! {
            let (#(#names,)*) = {
                #body
                (#(#names,)*)
            };
        }
    });
    quote!(#(#groups)*)
}

/// The most `let`s a body writes one after another (the models' largest body, the
/// bike's fused evaluation, has about 400).
const FLAT_LETS: usize = 1024;

/// The `let`s of one group in a longer body.
const GROUP: usize = 128;

fn vector(lets: TokenStream, exprs: Vec<TokenStream>, len: usize) -> TokenStream {
    let len = Literal::usize_unsuffixed(len);
    quote! {
        #lets
        ::flop_runtime::SVector::<f64, #len>::from([#(#exprs),*])
    }
}

fn matrix(model: &Model, plan: &BodyPlan, rows: usize, cols: usize) -> TokenStream {
    let roots = &plan.roots;
    let mut body = Body::new(model, &plan.names);
    let (lets, exprs) = body.emit(roots);
    let mut sets = Vec::new();
    for (k, e) in exprs.into_iter().enumerate() {
        if body.model.graph.as_const(roots[k]) == Some(0.0) {
            continue;
        }
        let (i, j) = index_pair(k, cols);
        sets.push(quote!(out[(#i, #j)] = #e;));
    }
    let (rows, cols) = (
        Literal::usize_unsuffixed(rows),
        Literal::usize_unsuffixed(cols),
    );
    let ty = quote!(::flop_runtime::SMatrix::<f64, #rows, #cols>);
    if sets.is_empty() {
        quote! { #lets #ty::zeros() }
    } else {
        quote! {
            #lets
            let mut out = #ty::zeros();
            #(#sets)*
            out
        }
    }
}

/// The text of a `#[doc = ".."]` attribute.
fn doc_text(attr: &syn::Attribute) -> Option<String> {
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

fn doc_lines(lines: &[String]) -> TokenStream {
    let docs = lines.iter().map(|l| quote!(#[doc = #l]));
    quote!(#(#docs)*)
}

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

/// The outputs y = c(x) of the `output` section: their bodies in the plant's module and
/// the `Outputs` implementation that calls them.
struct OutputItems {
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
fn output_items(model: &Model, plan: &Plan) -> Option<OutputItems> {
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
    fn bodies(&self, params: &Ident) -> TokenStream {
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
    fn trait_impl(&self, plant: &Ident, module: &Ident) -> TokenStream {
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
struct IndexItems {
    /// `NameStates`.
    states: Ident,
    /// `NameInputs`.
    inputs: Ident,
    /// The two structs, public in the plant's module.
    structs: TokenStream,
    /// `pub const STATE` and `pub const INPUT`, in the plant's inherent impl.
    consts: TokenStream,
}

/// Each name once, with its index: the first of a name declared twice (an error, after
/// which the stub must still compile).
fn unique_names(names: &[Ident]) -> Vec<(Literal, &Ident)> {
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
fn index_items(model: &Model) -> IndexItems {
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
fn lint_attrs(model: &Model) -> impl Iterator<Item = &syn::Attribute> {
    model.attrs.iter().filter(|a| {
        ["allow", "warn", "deny", "forbid", "expect"]
            .iter()
            .any(|l| a.path().is_ident(l))
    })
}

/// The named penalty terms: their body, the inherent `penalty_terms` and names, and
/// the `Plant` items that expose them.
struct PenaltyTerms {
    /// The plant's number of states.
    n: Literal,
    names: Vec<String>,
    docs: Vec<String>,
    body: TokenStream,
}

/// The items of the named penalty terms, or `None` when the plant names none.
fn penalty_terms_items(model: &Model, plan: &BodyPlan) -> Option<PenaltyTerms> {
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
    fn len(&self) -> Literal {
        Literal::usize_unsuffixed(self.names.len())
    }

    /// `pub fn penalty_terms(params, state) -> [f64; K]`, in the module.
    fn body(&self, params: &Ident) -> TokenStream {
        let (k, n, body) = (self.len(), &self.n, &self.body);
        quote! {
            #[inline]
            pub fn penalty_terms(params: &#params, state: &::flop_runtime::SVector<f64, #n>) -> [f64; #k] {
                #body
            }
        }
    }

    /// The inherent `PENALTY_TERM_NAMES` and `penalty_terms`.
    fn inherent(&self, module: &Ident) -> TokenStream {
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
    fn trait_items(&self) -> TokenStream {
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

/// Every item `plant!` defines for the plant `plant`, by name, with what it is: the
/// plant's struct, its parameters, its state and input names, and the module of its
/// bodies. (The emitters below name them the same way; the names are checked distinct
/// across an invocation before anything is emitted.)
pub fn generated_items(plant: &Ident) -> [(String, &'static str); 5] {
    [
        (plant.to_string(), "the plant's struct"),
        (format!("{plant}Params"), "the parameters struct"),
        (format!("{plant}States"), "the struct of state names"),
        (format!("{plant}Inputs"), "the struct of input names"),
        (
            module_name(plant).to_string(),
            "the module of the equations",
        ),
    ]
}

/// The module of a plant's bodies: `cart_pole_equations` for `CartPole`.
fn module_name(plant: &Ident) -> Ident {
    format_ident!("{}_equations", snake_case(&plant.to_string()))
}

/// A type name in snake case: `cart_pole` for `CartPole`.
pub(crate) fn snake_case(name: &str) -> String {
    let mut snake = String::new();
    let mut previous_lower = false;
    for ch in name.chars() {
        if ch.is_uppercase() && previous_lower {
            snake.push('_');
        }
        previous_lower = ch.is_lowercase() || ch.is_ascii_digit();
        snake.extend(ch.to_lowercase());
    }
    snake.trim_start_matches('_').to_string()
}

/// The `PlantParams` impl: the parameters by name and index, and which of them the
/// dynamics read (a controller refreshes what it caches only when one of those changes).
fn params_impl(model: &Model) -> TokenStream {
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

/// A fused evaluation's body from its roots (φ, a Jacobian, h and γ, in the order of
/// [`crate::derive::Derived::fused_roots`]): one straight-line body sharing every
/// temporary, returning a `FusedEval`.
fn fused_body(model: &Model, plan: &BodyPlan) -> TokenStream {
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

fn vector_fn(model: &Model, plan: &BodyPlan, len: usize) -> TokenStream {
    let mut body = Body::new(model, &plan.names);
    let (lets, exprs) = body.emit(&plan.roots);
    vector(lets, exprs, len)
}

fn scalar_fn(model: &Model, plan: &BodyPlan) -> TokenStream {
    let mut body = Body::new(model, &plan.names);
    let (lets, mut exprs) = body.emit(&plan.roots);
    let e = exprs.pop().unwrap_or_else(|| quote!(0.0));
    quote! { #lets #e }
}

/// Each parameter once (after a duplicate declaration, which is an error, the stub
/// must still compile), with its default and doc comments.
fn unique_params(model: &Model) -> Vec<(&Ident, f64, &[syn::Attribute])> {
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
