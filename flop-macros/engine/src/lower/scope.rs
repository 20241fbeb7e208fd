//! Names: the one namespace of parameters, states and inputs, the `let`s that extend
//! it, and where each kind of name may be used.

use std::collections::HashMap;

use syn::Ident;

use super::Lowerer;
use crate::errors::Ctxt;
use crate::graph::{Id, Var};

/// What a name stands for.
#[derive(Clone, Copy)]
pub(super) enum Binding {
    State(usize),
    Input(usize),
    Param(usize),
    Let(Id),
}

/// Where an expression sits, which decides the names it may use.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub(super) enum Context {
    /// Defaults and weights: numbers only.
    Constant,
    /// `dynamics`: states, inputs, parameters, lets and earlier `der(..)`.
    Dynamics,
    /// `let` of the cost block: states, inputs and parameters.
    CostLet,
    /// `penalty`: g(x) of states and parameters.
    Penalty,
    /// `input_penalty`: g(u) of inputs and parameters.
    InputPenalty,
    /// `output` (its `let`s and outputs): y = c(x) of states and parameters.
    Output,
    /// The body of a helper function: its arguments and `let`s only.
    Helper,
}

/// The names in scope and what they stand for.
#[derive(Clone, Default)]
pub(super) struct Scope {
    names: HashMap<String, Binding>,
}

impl Scope {
    /// Binds `name` for the rest of the block.
    pub(super) fn insert(&mut self, name: String, binding: Binding) {
        self.names.insert(name, binding);
    }
}

/// The declared names: their kinds (for the messages about reuse) and the scope they
/// make, which every block starts from.
pub(super) struct Declared {
    kinds: HashMap<String, &'static str>,
    /// Parameters, states and inputs.
    pub base: Scope,
}

/// "a parameter", "a state", "an input".
fn with_article(kind: &str) -> String {
    let article = if kind.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    };
    format!("{article} {kind}")
}

/// Names must be plain identifiers: a raw identifier (`r#type`) would become a Rust
/// keyword in the generated code.
pub(super) fn check_plain(cx: &mut Ctxt, name: &Ident) {
    if name.to_string().starts_with("r#") {
        cx.error(
            name.span(),
            "raw identifiers are not supported here; choose a name that is not a Rust keyword",
        );
    }
}

/// Declares parameters, states and inputs in one namespace; a name declared twice is
/// an error at its second declaration, which then stands for nothing.
pub(super) fn declare(
    cx: &mut Ctxt,
    params: &[(Ident, f64)],
    states: &[Ident],
    inputs: &[Ident],
) -> Declared {
    let all = params
        .iter()
        .enumerate()
        .map(|(i, (n, _))| (n, "parameter", Binding::Param(i)))
        .chain(
            states
                .iter()
                .enumerate()
                .map(|(i, n)| (n, "state", Binding::State(i))),
        )
        .chain(
            inputs
                .iter()
                .enumerate()
                .map(|(i, n)| (n, "input", Binding::Input(i))),
        );
    let mut declared = Declared {
        kinds: HashMap::new(),
        base: Scope::default(),
    };
    for (name, kind, binding) in all {
        check_plain(cx, name);
        let key = name.to_string();
        if let Some(prev) = declared.kinds.get(&key) {
            cx.error(
                name.span(),
                format!(
                    "`{key}` is already declared as {}; give this {kind} another name",
                    with_article(prev)
                ),
            );
        } else {
            declared.kinds.insert(key.clone(), kind);
            declared.base.names.insert(key, binding);
        }
    }
    declared
}

impl Lowerer<'_> {
    /// The node a name stands for here, or an error (and 0) when it is unknown or may
    /// not be used here.
    pub(super) fn lookup(&mut self, ident: &Ident) -> Id {
        let name = ident.to_string();
        let span = ident.span();
        // A name that cannot be used here is reported at its first use only.
        if self.misused.contains(&(name.clone(), self.context)) {
            return self.graph.constant(0.0);
        }
        let before = self.cx.count();
        let id = self.resolve(&name, span);
        if self.cx.count() > before {
            self.misused.insert((name, self.context));
        }
        id
    }

    fn resolve(&mut self, name: &str, span: proc_macro2::Span) -> Id {
        let name = name.to_string();
        let binding = self.scope.names.get(&name).copied();
        let ctx = self.context;
        let Some(binding) = binding else {
            return match name.as_str() {
                "PI" => self.graph.constant(std::f64::consts::PI),
                "E" => self.graph.constant(std::f64::consts::E),
                _ => {
                    let mut known: Vec<&String> = self.scope.names.keys().collect();
                    known.sort();
                    let hint = if ctx == Context::Helper {
                        let args = known
                            .iter()
                            .map(|k| format!("`{k}`"))
                            .collect::<Vec<_>>()
                            .join(", ");
                        format!("a helper sees only its arguments and its own `let`s ({args}): pass `{name}` as an argument")
                    } else if ctx == Context::Constant {
                        "defaults, targets and weights must be numbers (`PI` and `E` may be used)"
                            .to_string()
                    } else if known.is_empty() {
                        "nothing is declared here".to_string()
                    } else {
                        format!(
                            "the names in scope are {}",
                            known
                                .iter()
                                .map(|k| format!("`{k}`"))
                                .collect::<Vec<_>>()
                                .join(", ")
                        )
                    };
                    self.error(span, format!("unknown name `{name}`; {hint}"))
                }
            };
        };
        match (binding, ctx) {
            (Binding::Input(_), Context::Penalty) => {
                return self.error(
                    span,
                    format!("the input `{name}` cannot appear in `penalty`, which is g(x); put input terms in `input_penalty`"),
                )
            }
            (Binding::Input(_), Context::Output) => {
                return self.error(
                    span,
                    format!("the input `{name}` cannot appear in `output`, whose outputs are y = c(x) of the states and parameters; an output that the input moves at once is not one a reference can be given in"),
                )
            }
            (Binding::State(_), Context::InputPenalty) => {
                return self.error(
                    span,
                    format!("the state `{name}` cannot appear in `input_penalty`, which is g(u); put state terms in `penalty`"),
                )
            }
            (Binding::Let(id), Context::Penalty) if self.graph.deps(id).inputs != 0 => {
                return self.error(span, format!("`{name}` depends on an input and cannot appear in `penalty`, which is g(x)"))
            }
            (Binding::Let(id), Context::InputPenalty) if self.graph.deps(id).states != 0 => {
                return self.error(span, format!("`{name}` depends on a state and cannot appear in `input_penalty`, which is g(u)"))
            }
            _ => {}
        }
        match binding {
            Binding::State(i) => self.graph.var(Var::State(i)),
            Binding::Input(i) => self.graph.var(Var::Input(i)),
            Binding::Param(i) => self.graph.var(Var::Param(i)),
            Binding::Let(id) => id,
        }
    }

    /// Binds `let name = ..` to `id` for the rest of the block; a declared name may not
    /// be reused.
    pub(super) fn bind_let(&mut self, declared: &Declared, name: &Ident, id: Id) {
        check_plain(self.cx, name);
        let key = name.to_string();
        if let Some(kind) = declared.kinds.get(&key) {
            self.error(
                name.span(),
                format!(
                    "`{key}` is already declared as {}; give this `let` another name",
                    with_article(kind)
                ),
            );
            return;
        }
        if !matches!(
            self.graph.node(id),
            crate::graph::Node::Var(_) | crate::graph::Node::Const(_)
        ) {
            self.hints.entry(id).or_insert_with(|| key.clone());
        }
        self.scope.names.insert(key, Binding::Let(id));
    }

    /// Whether `name` stands for a parameter here.
    pub(super) fn is_param(&self, name: &Ident) -> bool {
        matches!(
            self.scope.names.get(&name.to_string()),
            Some(Binding::Param(_))
        )
    }

    /// Binds a helper's `let name = ..` to `id` for the rest of its body.
    pub(super) fn bind_local(&mut self, name: &Ident, id: Id) {
        check_plain(self.cx, name);
        if !matches!(
            self.graph.node(id),
            crate::graph::Node::Var(_) | crate::graph::Node::Const(_)
        ) {
            self.hints.entry(id).or_insert_with(|| name.to_string());
        }
        self.scope.insert(name.to_string(), Binding::Let(id));
    }

    /// Runs `f` with no names in scope and numbers only allowed (defaults, weights).
    pub(super) fn in_constant_context<T>(&mut self, f: impl FnOnce(&mut Self) -> T) -> T {
        let saved = std::mem::replace(&mut self.context, Context::Constant);
        let scope = std::mem::take(&mut self.scope);
        let out = f(self);
        self.scope = scope;
        self.context = saved;
        out
    }
}
