//! Angle states enter the dynamics 2π-periodically. The runtime moves an angle state
//! to within half a turn of its target before it evaluates anything at it
//! (`docs/dsl.md`, "Angle states"), which is harmless only where the equations do not
//! change under a full turn: `der(omega) = -theta + u` would give another rate at
//! θ + 2π, and the law another input (issue 37, item 5). This check proves
//! periodicity by construction and refuses what it cannot prove, at the user's term.
//!
//! A node is, in each angle state θ:
//! - *free* of it (it does not depend on θ);
//! - *linear*: k θ + c with k a whole number and c free (θ, −θ, θ + φ, 2 θ − ψ);
//! - *periodic*: `sin`, `cos` or `tan` of a linear node, or any operation whose
//!   operands are all free or periodic (`s * c`, `s.atan2(c)`, `if c > 0 ..`);
//! - *not periodic* otherwise: a linear node used any other way (`theta * theta`,
//!   `(theta / 2).sin()`, `if theta > 0 ..`), or an equation that is itself linear.
//!
//! The penalties are not checked: they are evaluated on the turn centred on the target
//! by definition (the cart-pole's swing-up potential exp(−a (θ ± π)²) is built on it).

use std::collections::HashSet;

use syn::Ident;

use super::Lowerer;
use crate::graph::{Binary, Id, Node, Unary, Var};
use crate::span::SpanRange;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Class {
    Free,
    Linear,
    Periodic,
    NotPeriodic,
}

/// Reports each term of the equations `f` that is not 2π-periodic in an angle state.
pub(super) fn check_periodic(
    lw: &mut Lowerer,
    f: &[Id],
    equation_spans: &[SpanRange],
    states: &[Ident],
    angle_states: &[bool],
) {
    for (k, _) in angle_states.iter().enumerate().filter(|(_, &a)| a) {
        let classes = classify(lw, k);
        let mut reported: HashSet<Id> = HashSet::new();
        for (i, &rate) in f.iter().enumerate() {
            let (node, whole) = match classes[rate.index()] {
                Class::Free | Class::Periodic => continue,
                Class::Linear => (rate, true),
                Class::NotPeriodic => (innermost(lw, &classes, rate), false),
            };
            if !reported.insert(node) {
                continue;
            }
            let theta = &states[k];
            let message = if whole {
                format!(
                    "`{theta}` is an angle state (`{theta}: angle`), and this equation is not 2π-periodic in it: it grows with `{theta}` itself; the runtime moves an angle to within half a turn of its target, which would change this rate. Use `{theta}` through `sin`, `cos` or `tan`, or declare it without `: angle`"
                )
            } else {
                format!(
                    "`{theta}` is an angle state (`{theta}: angle`), and this is not 2π-periodic in it: it uses `{theta}` other than through `sin`, `cos` or `tan` of a whole multiple of it; the runtime moves an angle to within half a turn of its target, which would change this value. Write it with `{theta}.sin()` and `{theta}.cos()`, or declare `{theta}` without `: angle`"
                )
            };
            let span = lw.spans.get(&node).copied().unwrap_or(equation_spans[i]);
            lw.cx.error_at(span, message);
        }
    }
}

/// The class of every node of the graph in angle state `k`. Nodes are interned after
/// their operands, so one pass in index order sees every operand's class first.
fn classify(lw: &Lowerer, k: usize) -> Vec<Class> {
    let graph = &lw.graph;
    let mut classes: Vec<Class> = Vec::with_capacity(graph.len());
    for index in 0..graph.len() {
        let id = Id(index as u32);
        let class = if graph.deps(id).states & (1u128 << k) == 0 {
            Class::Free
        } else {
            let of = |c: Id| classes[c.index()];
            let linear_or_free = |c: Id| matches!(of(c), Class::Linear | Class::Free);
            match graph.node(id) {
                Node::Var(Var::State(_)) => Class::Linear,
                Node::Unary(Unary::Neg, a) if of(a) == Class::Linear => Class::Linear,
                Node::Binary(Binary::Add | Binary::Sub, a, b)
                    if linear_or_free(a) && linear_or_free(b) =>
                {
                    Class::Linear
                }
                Node::Binary(Binary::Mul, a, b)
                    if (of(a) == Class::Linear && whole(graph.as_const(b)))
                        || (of(b) == Class::Linear && whole(graph.as_const(a))) =>
                {
                    Class::Linear
                }
                Node::Unary(Unary::Sin | Unary::Cos | Unary::Tan, a) if of(a) == Class::Linear => {
                    Class::Periodic
                }
                node => {
                    let periodic = node
                        .children()
                        .into_iter()
                        .all(|c| matches!(of(c), Class::Free | Class::Periodic));
                    if periodic {
                        Class::Periodic
                    } else {
                        Class::NotPeriodic
                    }
                }
            }
        };
        classes.push(class);
    }
    classes
}

fn whole(value: Option<f64>) -> bool {
    value.is_some_and(|v| v.fract() == 0.0)
}

/// The innermost term that is not periodic under `root`: a node not periodic none of
/// whose operands is (where the user's angle is used the wrong way).
fn innermost(lw: &Lowerer, classes: &[Class], root: Id) -> Id {
    let mut node = root;
    while let Some(inner) = lw
        .graph
        .node(node)
        .children()
        .into_iter()
        .find(|c| classes[c.index()] == Class::NotPeriodic)
    {
        node = inner;
    }
    node
}
