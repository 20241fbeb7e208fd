//! The body of one generated function: the cone of its roots as straight-line Rust
//! (named locals, shared nodes and `let`s, the rest inlined with exact parentheses),
//! the groups of guarded terms, and the vectors and matrices bodies return.

use std::collections::{HashMap, HashSet};

use proc_macro2::{Ident, Literal, Punct, Spacing, TokenStream};
use quote::{format_ident, quote};

use crate::graph::{Cmp, Id, Node, Var};
use crate::lower::Model;
use crate::ops::{Form, Prec};
use crate::plan::BodyPlan;

/// The deepest an emitted expression nests, in operators, before an inner part is
/// named by a `let`: deep enough for any expression a person writes (the models' run
/// to 9), shallow enough that rustc never recurses deeply on generated code.
pub(super) const MAX_INLINE_DEPTH: usize = 32;

/// Names a local may not take: the generated functions' own arguments and results, and
/// the values of Rust's prelude (`let None = ..` would be a pattern, not a binding).
/// A declared name among them gets `_` appended; a temporary a number.
pub(super) const INTERNAL: &[&str] = &[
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
pub(super) struct Body<'a> {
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
    pub(super) plain: bool,
}

impl<'a> Body<'a> {
    pub(super) fn new(model: &'a Model, plan_names: &'a HashMap<Id, String>) -> Self {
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
    pub(super) fn fresh(&mut self, hint: Option<&str>) -> Ident {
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

    pub(super) fn var_name(&self, v: Var) -> String {
        self.locals[&v].clone()
    }

    /// The name the user or the plan gave `id`, if any.
    pub(super) fn hint(&self, id: Id) -> Option<&String> {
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
    pub(super) fn emit(&mut self, roots: &[Id]) -> (TokenStream, Vec<TokenStream>) {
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
    pub(super) fn emit_guarded(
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
    pub(super) fn emit_nodes(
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
    pub(super) fn render(&mut self, id: Id) -> (TokenStream, Prec) {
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

    pub(super) fn at_least(&mut self, id: Id, min: Prec) -> TokenStream {
        let (t, p) = self.render(id);
        if p >= min {
            t
        } else {
            quote!((#t))
        }
    }

    pub(super) fn render_node(&mut self, node: Node) -> (TokenStream, Prec) {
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
pub(super) struct GuardLayout {
    before: Vec<Id>,
    groups: Vec<GuardGroup>,
    after: Vec<Id>,
}

/// The guards of one weight and the nodes only their terms need.
pub(super) struct GuardGroup {
    weight: Id,
    guards: Vec<Id>,
    inner: Vec<Id>,
}

/// The layout of a cone holding guards, or `None` when it holds none. A node belongs
/// to a weight's block when only that weight's terms reach it; whatever the roots
/// reach otherwise, or two weights' terms share, is computed before the blocks (or
/// after them, when it uses a guarded value).
pub(super) fn guard_groups(
    g: &crate::graph::Graph,
    roots: &[Id],
    cone: &[Id],
) -> Option<GuardLayout> {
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

pub(super) fn render_const(v: f64) -> (TokenStream, Prec) {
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
pub(super) fn index_pair(k: usize, cols: usize) -> (Literal, Literal) {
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
pub(super) fn let_statements(lets: Vec<(TokenStream, TokenStream)>) -> TokenStream {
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
pub(super) const FLAT_LETS: usize = 1024;

/// The `let`s of one group in a longer body.
pub(super) const GROUP: usize = 128;

pub(super) fn vector(lets: TokenStream, exprs: Vec<TokenStream>, len: usize) -> TokenStream {
    let len = Literal::usize_unsuffixed(len);
    quote! {
        #lets
        ::flop_runtime::SVector::<f64, #len>::from([#(#exprs),*])
    }
}

pub(super) fn matrix(model: &Model, plan: &BodyPlan, rows: usize, cols: usize) -> TokenStream {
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

pub(super) fn vector_fn(model: &Model, plan: &BodyPlan, len: usize) -> TokenStream {
    let mut body = Body::new(model, &plan.names);
    let (lets, exprs) = body.emit(&plan.roots);
    vector(lets, exprs, len)
}

pub(super) fn scalar_fn(model: &Model, plan: &BodyPlan) -> TokenStream {
    let mut body = Body::new(model, &plan.names);
    let (lets, mut exprs) = body.emit(&plan.roots);
    let e = exprs.pop().unwrap_or_else(|| quote!(0.0));
    quote! { #lets #e }
}
