//! Planning: what each generated function evaluates, decided before anything is
//! emitted.
//!
//! The stage between [`crate::derive`] and [`crate::emit`]: per function, the roots it
//! evaluates after the rewrites made for it (one shared reciprocal per repeated divisor,
//! [`crate::reciprocal`], which adds nodes to the graph), and the eliminations of the
//! costate solves planned from the structural zeros ([`crate::solve`]). Emission then
//! only reads the model and the plan.

use std::collections::HashMap;

use crate::derive::Derived;
use crate::graph::Id;
use crate::lower::Model;
use crate::reciprocal;
use crate::solve::{self, ShiftedSolve, WeightedSolve};

/// The roots one generated function evaluates, and the names the plan's rewrites gave
/// to the nodes they made (`inv_den`; a user's `let` name that follows its node).
pub struct BodyPlan {
    /// The roots, in the function's order.
    pub roots: Vec<Id>,
    /// Names of nodes made for this body, beside the model's own hints.
    pub names: HashMap<Id, String>,
}

/// Everything the generated plant evaluates, function by function.
pub struct Plan {
    /// f(x, u).
    pub dynamics: BodyPlan,
    /// φ(x).
    pub drift: BodyPlan,
    /// C.
    pub offset: BodyPlan,
    /// h(x), row-major n × m.
    pub input_matrix: BodyPlan,
    /// Φ(x), row-major n × n.
    pub drift_jacobian: BodyPlan,
    /// ∂(h(x) u)/∂x, row-major n × n.
    pub input_jacobian: BodyPlan,
    /// g(x), one root.
    pub penalty: BodyPlan,
    /// γ(x).
    pub penalty_gradient: BodyPlan,
    /// The named terms of g(x), one root each.
    pub penalty_terms: BodyPlan,
    /// g(u), one root.
    pub input_penalty: BodyPlan,
    /// ∇g(u).
    pub input_penalty_gradient: BodyPlan,
    /// ∇²g(u), row-major m × m.
    pub input_penalty_hessian: BodyPlan,
    /// The outputs y = c(x), one root each.
    pub outputs: BodyPlan,
    /// ∂c/∂x, row-major (outputs × states).
    pub output_jacobian: BodyPlan,
    /// Which states the outputs read (a column of ∂c/∂x that can be non-zero).
    pub output_states: Vec<bool>,
    /// The fused evaluation's roots: φ, Φ, h, γ.
    pub fused: BodyPlan,
    /// The re-linearised fused evaluation's roots, φ, Φ̃, h, γ; `None` when
    /// ∂(h u)/∂x ≡ 0 (a constant h), where it is the fused evaluation.
    pub relinearised: Option<BodyPlan>,
    /// The elimination of (Φ̃ᵀ + g I) λ = r (eq 84).
    pub shifted_solve: ShiftedSolve,
    /// The elimination of the S-weighted law's system (eq 97).
    pub weighted_solve: WeightedSolve,
    /// Which rows of h can be non-zero.
    pub input_rows: Vec<bool>,
    /// Whether g(u) is not identically 0.
    pub has_input_penalty: bool,
}

/// The plan of the stub emitted beside errors: every function of the successful
/// expansion, each evaluating zeros, so that the user's code that uses the plant
/// (`Name::new`, `default_cost`, the `Plant` and `PlantParams` traits) still compiles
/// and only the real errors are shown.
pub fn stub(model: &mut Model) -> Plan {
    let (n, m) = (model.states.len(), model.inputs.len());
    let zero = model.graph.constant(0.0);
    let zeros = |len: usize| BodyPlan {
        roots: vec![zero; len],
        names: HashMap::new(),
    };
    let none = vec![vec![false; n]; n];
    Plan {
        dynamics: zeros(n),
        drift: zeros(n),
        offset: zeros(n),
        input_matrix: zeros(n * m),
        drift_jacobian: zeros(n * n),
        input_jacobian: zeros(n * n),
        penalty: zeros(1),
        penalty_gradient: zeros(n),
        penalty_terms: zeros(model.cost.penalty_terms.len()),
        input_penalty: zeros(1),
        input_penalty_gradient: zeros(m),
        input_penalty_hessian: zeros(m * m),
        outputs: zeros(model.outputs.len()),
        output_jacobian: zeros(model.outputs.len() * n),
        output_states: vec![false; n],
        fused: zeros(n + n * n + n * m + n),
        relinearised: None,
        shifted_solve: solve::plan_shifted(&none),
        weighted_solve: solve::plan_weighted(&none, &vec![false; n]),
        input_rows: vec![false; n],
        has_input_penalty: false,
    }
}

/// The plan of a body evaluating `roots`: its divisors shared ([`reciprocal`]).
fn share_reciprocals(model: &mut Model, roots: &[Id]) -> BodyPlan {
    let rewritten = reciprocal::share_reciprocals(model, roots);
    BodyPlan {
        roots: rewritten.roots,
        names: rewritten.names,
    }
}

/// Plans every generated function of `model`; the rewrites add nodes to its graph.
pub fn plan(model: &mut Model, derived: &Derived) -> Plan {
    let n = model.states.len();
    let flat = |rows: &[Vec<Id>]| -> Vec<Id> { rows.iter().flatten().copied().collect() };
    let f = model.f.clone();
    let dynamics = share_reciprocals(model, &f);
    let drift = share_reciprocals(model, &derived.phi);
    let offset = share_reciprocals(model, &derived.c);
    let input_matrix = share_reciprocals(model, &flat(&derived.h));
    let drift_jacobian = share_reciprocals(model, &flat(&derived.phi_jac));
    let input_jacobian = share_reciprocals(model, &flat(&derived.hu_jac));
    let penalty = share_reciprocals(model, &[model.cost.penalty]);
    let penalty_gradient = share_reciprocals(model, &derived.gamma);
    let terms: Vec<Id> = model.cost.penalty_terms.iter().map(|(_, id)| *id).collect();
    let penalty_terms = share_reciprocals(model, &terms);
    let input_penalty = share_reciprocals(model, &[model.cost.input_penalty]);
    let input_penalty_gradient = share_reciprocals(model, &derived.gu_grad);
    let input_penalty_hessian = share_reciprocals(model, &flat(&derived.gu_hess));
    let output_roots: Vec<Id> = model.outputs.iter().map(|(_, id)| *id).collect();
    let outputs = share_reciprocals(model, &output_roots);
    let output_jacobian = share_reciprocals(model, &flat(&derived.output_jac));
    let fused = share_reciprocals(model, &derived.fused_roots());
    let g = &model.graph;
    let is_zero = |id: Id| g.as_const(id) == Some(0.0);
    let constant_h = derived.hu_jac.iter().flatten().all(|&id| is_zero(id));
    // Which entries of Φ̃ = Φ + ∂(h u)/∂x can be non-zero: the structure of the costate
    // systems, planned into straight-line eliminations.
    let phi_tilde: Vec<Vec<bool>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| !is_zero(derived.phi_jac[i][j]) || !is_zero(derived.hu_jac[i][j]))
                .collect()
        })
        .collect();
    // Rows of h that are zero for every x: no input reaches those states directly.
    let input_rows: Vec<bool> = derived
        .h
        .iter()
        .map(|row| row.iter().any(|&id| !is_zero(id)))
        .collect();
    let has_input_penalty = !is_zero(model.cost.input_penalty);
    let output_states: Vec<bool> = (0..n)
        .map(|k| derived.output_jac.iter().any(|row| !is_zero(row[k])))
        .collect();
    let relinearised =
        (!constant_h).then(|| share_reciprocals(model, &derived.relinearised_roots()));
    Plan {
        dynamics,
        drift,
        offset,
        input_matrix,
        drift_jacobian,
        input_jacobian,
        penalty,
        penalty_gradient,
        penalty_terms,
        input_penalty,
        input_penalty_gradient,
        input_penalty_hessian,
        outputs,
        output_jacobian,
        output_states,
        fused,
        relinearised,
        shifted_solve: solve::plan_shifted(&phi_tilde),
        weighted_solve: solve::plan_weighted(&phi_tilde, &input_rows),
        input_rows,
        has_input_penalty,
    }
}
