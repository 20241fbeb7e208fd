//! Actuators (thesis eq 85-89): `input { thrust: actuator(k = 10.0) }` makes the input
//! `thrust` a state driven by a new input `thrust_cmd`, through
//! der(thrust) = thrust_k · (thrust_cmd − thrust), with a new parameter `thrust_k`.

use quote::format_ident;
use syn::Ident;

use super::Lowerer;
use crate::ast::ActuatorDef;
use crate::graph::{Id, Var};
use crate::span::SpanRange;

/// An input declared as an actuator, after desugaring.
pub(super) struct Actuator {
    /// Its state index.
    pub state: usize,
    /// The index of its command input.
    pub input: usize,
    /// The index of its rate parameter.
    pub param: usize,
}

/// Turns each actuator input into a state (after the declared ones), its command into
/// the input in its place, and its rate into a parameter (after the declared ones).
pub(super) fn desugar(
    lw: &mut Lowerer,
    defs: &[ActuatorDef],
    states: &mut Vec<Ident>,
    inputs: &mut [Ident],
    params: &mut Vec<(Ident, f64)>,
) -> Vec<Actuator> {
    let mut actuators = Vec::new();
    for act in defs {
        let before = lw.cx.count();
        let k = lw.constant(
            &act.k,
            &format!("the rate `k` of the actuator `{}`", act.input),
        );
        if lw.cx.count() == before && !(k > 0.0) {
            lw.error_at(&act.k, format!("an actuator's rate must be > 0, found {k}"));
        }
        let Some(j) = inputs.iter().position(|i| *i == act.input) else {
            continue;
        };
        let k_name = format_ident!("{}_k", act.input, span = act.input.span());
        let cmd = format_ident!("{}_cmd", act.input, span = act.input.span());
        params.push((k_name, k));
        actuators.push(Actuator {
            state: states.len(),
            input: j,
            param: params.len() - 1,
        });
        states.push(act.input.clone());
        inputs[j] = cmd;
    }
    actuators
}

/// The generated equation of an actuator: its rate as a node, the equation's text for
/// the docs, and the tokens errors about it point at (the actuator's name).
pub(super) fn equation(
    lw: &mut Lowerer,
    a: &Actuator,
    states: &[Ident],
    inputs: &[Ident],
    params: &[(Ident, f64)],
) -> (Id, String, SpanRange) {
    let q = lw.graph.var(Var::State(a.state));
    let cmd = lw.graph.var(Var::Input(a.input));
    let k = lw.graph.var(Var::Param(a.param));
    let lag = lw.graph.sub(cmd, q);
    let rate = lw.graph.mul(k, lag);
    let (name, cmd_name, k_name) = (&states[a.state], &inputs[a.input], &params[a.param].0);
    let text = format!("der({name}) = {k_name} * ({cmd_name} - {name})   (actuator)");
    (rate, text, SpanRange::single(name.span()))
}
