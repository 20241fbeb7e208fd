//! The `dynamics` block: one `der(state) = ..;` per state (the actuators' are
//! generated), with `let`s and references to earlier equations.

use syn::Ident;

use super::actuators::{self, Actuator};
use super::scope::{Context, Declared};
use super::text::text_of;
use super::Lowerer;
use crate::ast::{DynStmt, PlantDef};
use crate::graph::{Id, Node};
use crate::span::SpanRange;

/// The lowered equations, in state order.
pub(super) struct Equations {
    /// f_i, the constant 0 where an equation is missing.
    pub f: Vec<Id>,
    /// Each equation's source text.
    pub equations: Vec<String>,
    /// The tokens of each equation's right side.
    pub equation_spans: Vec<SpanRange>,
}

/// Lowers the `dynamics` block: checks that every state has exactly one equation and
/// that `der(..)` names a state that is neither an actuator nor a disturbance (whose
/// derivative is 0, written by the engine).
#[allow(clippy::too_many_arguments)] // each is one piece of the plant, named by its role
pub(super) fn lower_dynamics(
    lw: &mut Lowerer,
    def: &PlantDef,
    declared: &Declared,
    states: &[Ident],
    disturbances: &[bool],
    inputs: &[Ident],
    params: &[(Ident, f64)],
    actuators: &[Actuator],
) -> Equations {
    lw.states = states.to_vec();
    lw.ders = vec![None; states.len()];
    lw.scope = declared.base.clone();
    lw.context = Context::Dynamics;
    let mut equations = vec![String::new(); states.len()];
    let mut equation_spans = vec![SpanRange::single(def.name.span()); states.len()];
    for a in actuators {
        let (rate, text, span) = actuators::equation(lw, a, states, inputs, params);
        lw.ders[a.state] = Some(rate);
        equations[a.state] = text;
        equation_spans[a.state] = span;
    }
    let constant = lw.graph.constant(0.0);
    for (i, state) in states.iter().enumerate() {
        if disturbances.get(i) == Some(&true) {
            lw.ders[i] = Some(constant);
            equations[i] = format!("der({state}) = 0 (a disturbance: constant in the model)");
            equation_spans[i] = SpanRange::single(state.span());
        }
    }
    match &def.dynamics {
        None => {
            lw.error(
                def.span,
                "the plant has no `dynamics { .. }` section; give one `der(state) = ..;` per state",
            );
        }
        Some((_, stmts)) => {
            for stmt in stmts {
                match stmt {
                    DynStmt::Let(l) => lw.lower_let(l, Some(declared)),
                    DynStmt::Der {
                        state,
                        value,
                        tokens,
                    } => {
                        let id = lw.expr(value);
                        match states.iter().position(|s| s == state) {
                            None => {
                                let list = states
                                    .iter()
                                    .map(|s| format!("`{s}`"))
                                    .collect::<Vec<_>>()
                                    .join(", ");
                                lw.error(
                                    state.span(),
                                    format!(
                                        "`{state}` is not a state; `der(..)` takes one of {list}"
                                    ),
                                );
                            }
                            Some(i) if actuators.iter().any(|a| a.state == i) => {
                                lw.error(
                                    state.span(),
                                    format!("`{state}` is an actuator: its equation `der({state}) = {state}_k * ({state}_cmd - {state})` is generated; remove this one"),
                                );
                            }
                            Some(i) if disturbances.get(i) == Some(&true) => {
                                lw.error(
                                    state.span(),
                                    format!("`{state}` is a disturbance (`{state}: disturbance`): it is constant in the model, `der({state}) = 0`, and the estimator lets it drift through its process noise; remove this equation, or declare `{state}` a plain state"),
                                );
                            }
                            Some(i) if lw.ders[i].is_some() => {
                                lw.error(
                                    state.span(),
                                    format!("`der({state})` is defined twice; keep one equation"),
                                );
                            }
                            Some(i) => {
                                lw.ders[i] = Some(id);
                                equations[i] = format!("der({state}) = {}", text_of(tokens));
                                equation_spans[i] = SpanRange::of(value);
                                if !matches!(lw.graph.node(id), Node::Var(_) | Node::Const(_)) {
                                    lw.hints.entry(id).or_insert(format!("der_{state}"));
                                }
                            }
                        }
                    }
                }
            }
            for (i, s) in states.iter().enumerate() {
                if lw.ders[i].is_none() {
                    lw.error(
                        s.span(),
                        format!(
                            "the state `{s}` has no equation; add `der({s}) = ..;` to `dynamics`"
                        ),
                    );
                }
            }
        }
    }
    let missing = lw.graph.constant(0.0);
    let f = lw.ders.iter().map(|d| d.unwrap_or(missing)).collect();
    Equations {
        f,
        equations,
        equation_spans,
    }
}

/// Every disturbance state must enter some equation: one that none reads can neither
/// be estimated nor cancelled. Reported at the state's declaration.
pub(super) fn check_disturbances_reach(
    lw: &mut Lowerer,
    f: &[Id],
    states: &[Ident],
    disturbances: &[bool],
) {
    let read = f
        .iter()
        .fold(0u128, |bits, &id| bits | lw.graph.deps(id).states);
    for (i, state) in states.iter().enumerate() {
        if disturbances.get(i) == Some(&true) && read & (1u128 << i) == 0 {
            lw.error(
                state.span(),
                format!("the disturbance `{state}` enters no equation of `dynamics`, so no measurement can find it and no input can cancel it; add it where it acts, e.g. `der(v) = (force + {state}) / mass;`, or remove it"),
            );
        }
    }
}
