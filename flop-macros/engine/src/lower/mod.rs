//! Lowering: resolves names, checks the plant's declarations, and turns every DSL
//! expression into nodes of the [`Graph`].
//!
//! Errors are collected in the invocation's [`Ctxt`], not thrown: lowering goes on
//! after a mistake (the faulty expression becomes the constant 0) so that the user
//! sees every error of the invocation at once, each pointing at their own tokens.
//!
//! One module per job: `scope` (names, what they stand for and where they may be
//! used), `actuators` (the desugaring of `input { u: actuator(k = ..) }`),
//! `dynamics` (the `der(..)` equations), `cost` (the weights, Δτ and the
//! penalties, with their checks), `expr` (expressions into graph nodes) and
//! `text` (source text for the generated doc comments).

mod actuators;
mod angles;
mod cost;
mod dynamics;
mod expr;
mod helpers;
mod outputs;
mod scope;
mod text;

use std::collections::HashMap;

use crate::span::SpanRange;
use syn::Ident;

use crate::ast::{PlantDef, SharedDef};
use crate::errors::Ctxt;
use crate::graph::{Graph, Id, MAX_VARS};
use scope::{Context, Scope};

/// The plant after lowering: declarations, equations as graph nodes, and the cost
/// settings as numbers.
pub struct Model {
    /// Outer attributes of the invocation (doc comments).
    pub attrs: Vec<syn::Attribute>,
    /// Visibility of the generated items.
    pub vis: syn::Visibility,
    /// The plant's type name.
    pub name: Ident,
    /// Parameters and their default values.
    pub params: Vec<(Ident, f64)>,
    /// The doc comments of each parameter (none for the actuators' rates).
    pub param_docs: Vec<Vec<syn::Attribute>>,
    /// The doc comments of states and inputs, by name.
    pub name_docs: Vec<(Ident, Vec<syn::Attribute>)>,
    /// State names, in order.
    pub states: Vec<Ident>,
    /// Whether each state is an angle (`state { theta: angle }`), compared with its
    /// target modulo a turn; actuator states never are.
    pub angle_states: Vec<bool>,
    /// Whether each state is a disturbance (`state { d: disturbance }`): its derivative
    /// is 0 in the model, a filter estimates it, and the controller's target follows
    /// the estimate (offset-free control, `docs/theory.md` §26).
    pub disturbance_states: Vec<bool>,
    /// Input names, in order.
    pub inputs: Vec<Ident>,
    /// The expression graph.
    pub graph: Graph,
    /// f_i(x, u, p) for each state, in state order.
    pub f: Vec<Id>,
    /// The source text of each `der(..) = ..` equation, in state order.
    pub equations: Vec<String>,
    /// The tokens of each `der(..)` statement's right side, in state order.
    pub equation_spans: Vec<SpanRange>,
    /// Names given by the user's `let`s, used to name temporaries.
    pub hints: HashMap<Id, String>,
    /// The first source span each node came from, to point errors at terms.
    pub spans: HashMap<Id, SpanRange>,
    /// The cost settings.
    pub cost: CostModel,
    /// The outputs y = c(x) of the `output` section, in order, with their values.
    pub outputs: Vec<(Ident, Id)>,
}

/// The `cost` block, lowered.
pub struct CostModel {
    /// x_T.
    pub target: Vec<f64>,
    /// Q, row-major n × n.
    pub q: Vec<Vec<f64>>,
    /// S, row-major n × n (zero when not given).
    pub s: Vec<Vec<f64>>,
    /// R, row-major m × m.
    pub r: Vec<Vec<f64>>,
    /// Δτ.
    pub dtau: f64,
    /// g(x), the sum of every `penalty` term; the constant 0 when none is given.
    pub penalty: Id,
    /// The named terms of g(x), `penalty name = ..;`, in order, with their values.
    pub penalty_terms: Vec<(Ident, Id)>,
    /// g(u), the constant 0 when not given.
    pub input_penalty: Id,
    /// Source text of the penalties, for the doc comments.
    pub penalty_text: Option<String>,
    /// Source text of the input penalty.
    pub input_penalty_text: Option<String>,
}

impl CostModel {
    /// The cost of a plant whose `cost` block is missing: zero weights, Δτ = 1.
    pub(crate) fn empty(n: usize, m: usize, zero: Id) -> Self {
        CostModel {
            target: vec![0.0; n],
            q: vec![vec![0.0; n]; n],
            s: vec![vec![0.0; n]; n],
            r: vec![vec![0.0; m]; m],
            dtau: 1.0,
            penalty: zero,
            penalty_terms: Vec::new(),
            input_penalty: zero,
            penalty_text: None,
            input_penalty_text: None,
        }
    }
}

/// The state of the lowering: the graph being built and what names stand for.
struct Lowerer<'a> {
    graph: Graph,
    cx: &'a mut Ctxt,
    /// What each name in scope stands for, here.
    scope: Scope,
    /// Where names may be used, here.
    context: Context,
    spans: HashMap<Id, SpanRange>,
    hints: HashMap<Id, String>,
    states: Vec<Ident>,
    /// `der(state)` values defined so far.
    ders: Vec<Option<Id>>,
    /// Names already reported as unknown or not allowed, with where.
    misused: std::collections::HashSet<(String, Context)>,
    /// The helpers this plant may call.
    helpers: helpers::Helpers<'a>,
    /// The helpers being inlined, outermost first (a recursion shows as a repeat).
    calls: Vec<String>,
    /// How many helper calls were inlined so far.
    inlined: usize,
    /// The helpers of a cycle already reported.
    recursive: std::collections::HashSet<String>,
    /// Whether helper calls were reported nesting too deep.
    too_deep: bool,
}

impl<'a> Lowerer<'a> {
    /// A lowering into an empty graph with nothing in scope, in `context`.
    fn new(cx: &'a mut Ctxt, helpers: helpers::Helpers<'a>, context: Context) -> Self {
        Lowerer {
            graph: Graph::new(),
            cx,
            scope: Scope::default(),
            context,
            spans: HashMap::new(),
            hints: HashMap::new(),
            states: Vec::new(),
            ders: Vec::new(),
            misused: Default::default(),
            helpers,
            calls: Vec::new(),
            inlined: 0,
            recursive: Default::default(),
            too_deep: false,
        }
    }
}

/// Lowers a parsed plant, with the parameters and helpers of its invocation's
/// `shared` block. Errors go to `cx`; the model is returned whenever the declarations
/// were usable enough to build one.
pub fn lower(def: PlantDef, shared: Option<&SharedDef>, cx: &mut Ctxt) -> Option<Model> {
    let shared_helpers = shared.map_or(&[][..], |s| &s.helpers[..]);
    let helpers = helpers::Helpers::new(cx, shared_helpers, &def.helpers);
    let mut lw = Lowerer::new(cx, helpers, Context::Constant);

    // A plant named like a primitive type would shadow it in the user's module (and
    // in the generated signatures): no stub is emitted for it.
    const PRIMITIVES: &[&str] = &[
        "f32", "f64", "i8", "i16", "i32", "i64", "i128", "isize", "u8", "u16", "u32", "u64",
        "u128", "usize", "bool", "char", "str",
    ];
    if PRIMITIVES.contains(&def.name.to_string().as_str()) {
        lw.error(
            def.span,
            format!("a plant may not be named `{}`, the name of a primitive type; choose a type name such as `Pendulum`", def.name),
        );
        return None;
    }
    lw.check_helpers();
    // Parameters: the shared block's first, then the plant's own; defaults are folded
    // to numbers.
    // Parameters: the shared block's first, then the plant's own (one that repeats a
    // shared name is reported and left out); defaults are folded to numbers.
    let mut param_defs: Vec<&crate::ast::ParamDef> = Vec::new();
    if let Some(s) = shared {
        param_defs.extend(&s.params);
    }
    for p in &def.params {
        match shared {
            Some(s) if s.params.iter().any(|q| q.name == p.name) => {
                lw.error(
                    p.name.span(),
                    format!(
                        "`{}` is a parameter of the shared block `{}`, which every plant of this invocation has: remove it here (its default is set in `shared {} {{ params {{ .. }} }}`)",
                        p.name, s.name, s.name
                    ),
                );
            }
            _ => param_defs.push(p),
        }
    }
    let mut params = Vec::new();
    for p in &param_defs {
        let v = lw.constant(&p.default, &format!("the default of `{}`", p.name));
        params.push((p.name.clone(), v));
    }
    let mut states = declared_list(&mut lw, &def, def.states.as_ref(), "state", "x, v");
    let mut inputs = declared_list(&mut lw, &def, def.inputs.as_ref(), "input", "force");
    let declared_states = states.len();
    let mut angle_states: Vec<bool> = states
        .iter()
        .map(|s| def.angle_states.contains(s))
        .collect();
    let actuators = actuators::desugar(
        &mut lw,
        &def.actuators,
        &mut states,
        &mut inputs,
        &mut params,
    );
    angle_states.resize(states.len(), false);
    let mut disturbance_states: Vec<bool> = states
        .iter()
        .map(|s| def.disturbance_states.contains(s))
        .collect();
    disturbance_states.resize(states.len(), false);
    for (what, len) in [
        ("states", states.len()),
        ("inputs", inputs.len()),
        ("params", params.len()),
    ] {
        if len > MAX_VARS {
            lw.error(def.span, format!("at most {MAX_VARS} {what} are supported"));
            return None;
        }
    }
    let declared = scope::declare(lw.cx, &params, &states, &inputs);
    if lw.cx.count() > 0 && (states.is_empty() || inputs.is_empty()) {
        return None;
    }

    let before = lw.cx.count();
    let dynamics::Equations {
        f,
        equations,
        equation_spans,
    } = dynamics::lower_dynamics(
        &mut lw,
        &def,
        &declared,
        &states,
        &disturbance_states,
        &inputs,
        &params,
        &actuators,
    );
    if lw.cx.count() == before {
        angles::check_periodic(&mut lw, &f, &equation_spans, &states, &angle_states);
        dynamics::check_disturbances_reach(&mut lw, &f, &states, &disturbance_states);
    }

    let (n, m) = (states.len(), inputs.len());
    let cost = match &def.cost {
        None => {
            lw.error(
                def.span,
                format!(
                    "the plant has no `cost {{ .. }}` block; add at least `cost {{ Q = diag({}); R = diag({}); dtau = 0.1; }}`",
                    vec!["1.0"; n.max(1)].join(", "),
                    vec!["1.0"; m.max(1)].join(", ")
                ),
            );
            let zero = lw.graph.constant(0.0);
            CostModel::empty(n, m, zero)
        }
        Some(c) => cost::lower_cost(&mut lw, c, &declared, &states, declared_states, m),
    };
    let outputs = match &def.output {
        Some(o) => outputs::lower_outputs(&mut lw, o, &declared),
        None => Vec::new(),
    };

    let mut param_docs: Vec<Vec<syn::Attribute>> =
        param_defs.iter().map(|p| p.docs.clone()).collect();
    param_docs.resize(params.len(), Vec::new());
    Some(Model {
        param_docs,
        name_docs: def.name_docs,
        attrs: def.attrs,
        vis: def.vis,
        name: def.name,
        params,
        states,
        angle_states,
        disturbance_states,
        inputs,
        graph: lw.graph,
        f,
        equations,
        equation_spans,
        hints: lw.hints,
        spans: lw.spans,
        cost,
        outputs,
    })
}

/// A helper of a `shared` block on its own, for its plain Rust function: a model whose
/// parameters are the helper's arguments (no states, inputs or cost), and the nodes of
/// its result. Errors go to `cx`.
pub fn lower_helper(
    shared: &SharedDef,
    helper: &crate::ast::HelperDef,
    cx: &mut Ctxt,
) -> (Model, Vec<Id>) {
    let helpers = helpers::Helpers::new(cx, &shared.helpers, &[]);
    let mut lw = Lowerer::new(cx, helpers, Context::Helper);
    let args: Vec<Id> = (0..helper.args.len().min(MAX_VARS))
        .map(|i| lw.graph.var(crate::graph::Var::Param(i)))
        .collect();
    if helper.args.len() > MAX_VARS {
        lw.error(
            helper.name.span(),
            format!("a helper takes at most {MAX_VARS} arguments"),
        );
    }
    let roots = match lw.inline_body(helper, &args) {
        helpers::Value::One(id) => vec![id],
        helpers::Value::Many(ids) => ids,
    };
    let zero = lw.graph.constant(0.0);
    let model = Model {
        attrs: Vec::new(),
        vis: shared.vis.clone(),
        name: helper.name.clone(),
        params: helper.args.iter().map(|a| (a.clone(), 0.0)).collect(),
        param_docs: vec![Vec::new(); helper.args.len()],
        name_docs: Vec::new(),
        states: Vec::new(),
        angle_states: Vec::new(),
        disturbance_states: Vec::new(),
        inputs: Vec::new(),
        graph: lw.graph,
        f: Vec::new(),
        equations: Vec::new(),
        equation_spans: Vec::new(),
        hints: lw.hints,
        spans: lw.spans,
        cost: CostModel::empty(0, 0, zero),
        outputs: Vec::new(),
    };
    (model, roots)
}

/// The names of the `state` or `input` section, with an error when the section is
/// missing or empty (`example` is what to write instead).
fn declared_list(
    lw: &mut Lowerer,
    def: &PlantDef,
    section: Option<&(proc_macro2::Span, Vec<Ident>)>,
    what: &str,
    example: &str,
) -> Vec<Ident> {
    match section {
        None => {
            lw.error(
                def.span,
                format!("the plant has no `{what} {{ .. }}` section; declare its {what}s, as in `{what} {{ {example} }}`"),
            );
            Vec::new()
        }
        Some((span, s)) if s.is_empty() => {
            lw.error(
                *span,
                format!("the plant needs at least one {what}, as in `{what} {{ {example} }}`"),
            );
            Vec::new()
        }
        Some((_, s)) => {
            // A name given twice in one list is reported and declared once, so that
            // nothing else (its equation, the sizes of Q and R) counts it twice.
            let mut unique: Vec<Ident> = Vec::new();
            for name in s {
                if unique.contains(name) {
                    lw.cx.error(
                        name.span(),
                        format!("`{name}` is declared twice in `{what} {{ .. }}`; remove one"),
                    );
                } else {
                    unique.push(name.clone());
                }
            }
            unique
        }
    }
}

#[cfg(test)]
mod tests {
    use quote::quote;

    fn errors(src: proc_macro2::TokenStream) -> Vec<String> {
        match crate::analyse(src) {
            Ok(_) => Vec::new(),
            Err((errors, _)) => errors.iter().map(|e| e.to_string()).collect(),
        }
    }

    #[test]
    fn angle_states_are_marked_and_actuator_states_never_are() {
        let src = quote! {
            P {
                state { x, theta: angle, omega }
                input { u: actuator(k = 5.0) }
                dynamics { der(x) = omega; der(theta) = omega; der(omega) = theta.sin() + u; }
                cost { Q = diag(1.0, 1.0, 1.0); R = diag(1.0); dtau = 0.1; }
            }
        };
        let Ok(mut a) = crate::analyse(src.clone()) else {
            panic!("the plant lowers")
        };
        assert_eq!(a.model.angle_states, [false, true, false, false]);
        let plan = a.plan();
        let code = crate::emit::emit(&a.model, &plan).to_string();
        assert!(
            code.contains("const ANGLE_STATES : [bool ; 4] = [false , true , false , false] ;"),
            "{code}"
        );
    }

    #[test]
    fn disturbance_states_are_constant_marked_and_emitted_only_when_declared() {
        let src = quote! {
            P {
                state { x, v, d: disturbance }
                input { u }
                dynamics { der(x) = v; der(v) = u + d; }
                cost { Q = diag(1.0, 1.0, 0.0); R = diag(1.0); dtau = 0.1; }
            }
        };
        let Ok(mut a) = crate::analyse(src) else {
            panic!("the plant lowers")
        };
        assert_eq!(a.model.disturbance_states, [false, false, true]);
        assert_eq!(a.model.graph.as_const(a.model.f[2]), Some(0.0));
        assert!(a.model.equations[2].starts_with("der(d) = 0"));
        let plan = a.plan();
        let code = crate::emit::emit(&a.model, &plan).to_string();
        assert!(
            code.contains("const DISTURBANCE_STATES : [bool ; 3] = [false , false , true] ;"),
            "{code}"
        );
        // A plant without one keeps the trait's default: its code is unchanged.
        let Ok(mut plain) = crate::analyse(quote! {
            P { state { x } input { u } dynamics { der(x) = u; }
                cost { Q = diag(1.0); R = diag(1.0); dtau = 0.1; } }
        }) else {
            panic!("the plant lowers")
        };
        let plan = plain.plan();
        let code = crate::emit::emit(&plain.model, &plan).to_string();
        assert!(!code.contains("DISTURBANCE_STATES"), "{code}");
    }

    #[test]
    fn a_disturbance_with_an_equation_or_read_by_none_is_refused_at_its_name() {
        let written = errors(quote! {
            P { state { x, d: disturbance } input { u }
                dynamics { der(x) = u + d; der(d) = 0.0; }
                cost { Q = diag(1.0, 0.0); R = diag(1.0); dtau = 0.1; } }
        });
        assert_eq!(written.len(), 1, "{written:?}");
        assert!(
            written[0].starts_with(
                "`d` is a disturbance (`d: disturbance`): it is constant in the model"
            ),
            "{written:?}"
        );
        let unread = errors(quote! {
            P { state { x, d: disturbance } input { u }
                dynamics { der(x) = u; }
                cost { Q = diag(1.0, 0.0); R = diag(1.0); dtau = 0.1; } }
        });
        assert_eq!(
            unread,
            ["the disturbance `d` enters no equation of `dynamics`, so no measurement can find it and no input can cancel it; add it where it acts, e.g. `der(v) = (force + d) / mass;`, or remove it"]
        );
        let unknown = errors(quote! {
            P { state { x, d: disturbence } input { u } dynamics { der(x) = u; }
                cost { Q = diag(1.0, 0.0); R = diag(1.0); dtau = 0.1; } }
        });
        assert!(
            unknown[0].contains("unknown kind `disturbence`")
                && unknown[0].contains("`disturbance` (a constant"),
            "{unknown:?}"
        );
    }

    /// The errors of a pendulum-like plant with the angle `theta` and the equation
    /// `der(omega) = <rate>`, with the text each error covers.
    fn angle_errors(rate: &str, penalty: &str) -> Vec<(String, String)> {
        let src = format!(
            "P {{ params {{ phi: 0.3 }} state {{ theta: angle, omega }} input {{ u }} \
             dynamics {{ der(theta) = omega; der(omega) = {rate}; }} \
             cost {{ Q = diag(1.0, 1.0); R = diag(1.0); dtau = 0.1; {penalty} }} }}"
        );
        match crate::analyse(src.parse().unwrap()) {
            Ok(_) => Vec::new(),
            Err((errors, _)) => errors
                .iter()
                .map(|e| {
                    let (a, b) = (e.span().start().column, e.span().end().column);
                    (e.to_string(), src[a..b].to_string())
                })
                .collect(),
        }
    }

    #[test]
    fn an_angle_used_other_than_periodically_in_the_dynamics_is_refused_at_the_term() {
        // Issue 37, item 5: the runtime's wrap changed these rates without a word.
        for (rate, term) in [
            ("-theta + u", "-theta + u"),
            ("theta * theta + u", "theta * theta"),
            ("(theta * 0.5).sin() + u", "theta * 0.5"),
            (
                "u + if theta > 0.0 { 1.0 } else { -1.0 }",
                "if theta > 0.0 { 1.0 } else { -1.0 }",
            ),
            (
                "theta.sin() + (theta + phi).powi(2) * u",
                "(theta + phi).powi(2)",
            ),
            ("omega.atan2(theta) + u", "omega.atan2(theta)"),
        ] {
            let found = angle_errors(rate, "");
            assert_eq!(found.len(), 1, "{rate}: {found:?}");
            let (message, covered) = &found[0];
            assert!(
                message.starts_with("`theta` is an angle state (`theta: angle`)"),
                "{rate}: {message}"
            );
            assert_eq!(covered, term, "{rate}: {message}");
        }
        // Periodic uses pass: whole multiples and shifts inside sin, cos and tan, and
        // anything built from periodic parts.
        for rate in [
            "-9.81 * theta.sin() + u",
            "(2.0 * theta - phi).cos() * omega + (theta + omega).sin() + u",
            "(-theta).tan().atan() + theta.sin().atan2(theta.cos()) + u",
            "u + if theta.cos() > 0.0 { 1.0 } else { -1.0 }",
            "omega * omega + u",
        ] {
            assert!(angle_errors(rate, "").is_empty(), "{rate}");
        }
        // A penalty is evaluated on the turn centred on the target, by definition (the
        // cart-pole's swing-up potential): it is not checked.
        assert!(angle_errors("theta.sin() + u", "penalty = theta * theta;").is_empty());
    }

    #[test]
    fn angle_marks_states_only_and_a_misspelt_kind_lists_the_kinds() {
        let kind = errors(quote! { P { state { theta: angel } } });
        assert_eq!(kind.len(), 1);
        assert!(
            kind[0]
                .starts_with("unknown kind `angel` for the state `theta`; the kinds are `angle`"),
            "{kind:?}"
        );
        let input = errors(quote! { P { state { x } input { u: angle } } });
        assert!(
            input[0].starts_with("`angle` marks a state")
                && input[0].contains("`u: actuator(k = 10.0)`"),
            "{input:?}"
        );
        let param = errors(quote! { P { params { p: angle } state { x } } });
        assert!(
            param[0].starts_with("`angle` marks a state") && param[0].contains("`p: 1.0`"),
            "{param:?}"
        );
    }
}
