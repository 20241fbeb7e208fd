//! Derivation: from the lowered equations to every quantity the controllers need.
//!
//! f = φ(x) + h(x) u + C is split by differentiating with respect to the inputs
//! (h = ∂f/∂u), checking that h does not depend on any input (f is affine in u), and
//! substituting u = 0 for φ + C. The Jacobians come from [`crate::diff::tangents`].

use std::collections::HashMap;

use crate::diff::tangents;
use crate::errors::Ctxt;
use crate::graph::{Binary, Graph, Id, Node, Unary, Var};
use crate::lower::Model;
use crate::span::SpanRange;

/// Every expression the generated plant evaluates, as nodes of the model's graph.
pub struct Derived {
    /// φ_i(x).
    pub phi: Vec<Id>,
    /// h_ij(x), row-major n × m.
    pub h: Vec<Vec<Id>>,
    /// C_i: the summands of f(x, 0) that depend on no state.
    pub c: Vec<Id>,
    /// Φ_ik = ∂φ_i/∂x_k.
    pub phi_jac: Vec<Vec<Id>>,
    /// ∂(h(x) u)_i / ∂x_k.
    pub hu_jac: Vec<Vec<Id>>,
    /// Φ̃_ik = Φ_ik + ∂(h(x) u)_i/∂x_k: the Jacobian of f at (x, u), which a law
    /// re-linearised about the last input uses.
    pub phi_tilde_jac: Vec<Vec<Id>>,
    /// γ_k = ∂g/∂x_k.
    pub gamma: Vec<Id>,
    /// ∂g(u)/∂u_j.
    pub gu_grad: Vec<Id>,
    /// ∂²g(u)/∂u_j∂u_l.
    pub gu_hess: Vec<Vec<Id>>,
    /// ∂c_i/∂x_k of the outputs y = c(x), row-major (outputs × states).
    pub output_jac: Vec<Vec<Id>>,
}

impl Derived {
    /// The roots of the fused evaluation, in the order `FusedEval` holds them: φ, Φ
    /// (row-major), h (row-major), γ.
    pub fn fused_roots(&self) -> Vec<Id> {
        self.fused_roots_with(&self.phi_jac)
    }

    /// The roots of the re-linearised fused evaluation: as [`Derived::fused_roots`],
    /// with Φ̃ = Φ + ∂(h u)/∂x in place of Φ.
    pub fn relinearised_roots(&self) -> Vec<Id> {
        self.fused_roots_with(&self.phi_tilde_jac)
    }

    fn fused_roots_with(&self, jacobian: &[Vec<Id>]) -> Vec<Id> {
        self.phi
            .iter()
            .chain(jacobian.iter().flatten())
            .chain(self.h.iter().flatten())
            .chain(&self.gamma)
            .copied()
            .collect()
    }
}

/// Splits the top-level sum `id` into signed terms, in order (iteratively: a sum of n
/// terms is a tree n deep).
fn summands(g: &Graph, id: Id, sign: bool, out: &mut Vec<(bool, Id)>) {
    let mut stack = vec![(id, sign)];
    while let Some((id, sign)) = stack.pop() {
        match g.node(id) {
            Node::Binary(Binary::Add, a, b) => stack.extend([(b, sign), (a, sign)]),
            Node::Binary(Binary::Sub, a, b) => stack.extend([(b, !sign), (a, sign)]),
            Node::Unary(Unary::Neg, a) => stack.push((a, !sign)),
            _ => out.push((sign, id)),
        }
    }
}

fn resum(g: &mut Graph, terms: &[(bool, Id)]) -> Id {
    let mut acc = g.constant(0.0);
    for &(positive, t) in terms {
        acc = if positive {
            g.add(acc, t)
        } else {
            g.sub(acc, t)
        };
    }
    acc
}

/// Finds the smallest subterm of `root` that is not affine in input `j`, and where it
/// came from in the source.
fn nonaffine_term(model: &mut Model, root: Id, j: usize) -> Option<SpanRange> {
    let cone = model.graph.cone(&[root]);
    let d = tangents(&mut model.graph, &cone, &[Var::Input(j)]);
    let bad: HashMap<Id, bool> = cone
        .iter()
        .zip(&d)
        .map(|(&id, t)| (id, model.graph.deps(t[0]).inputs != 0))
        .collect();
    // The minimal bad nodes: bad, with no bad child.
    let mut minimal: Vec<Id> = cone
        .iter()
        .copied()
        .filter(|id| bad[id] && model.graph.node(*id).children().iter().all(|c| !bad[c]))
        .collect();
    minimal.sort();
    // Nodes made by simplification may have no span: go up to the nearest ancestor
    // that came from the source.
    for start in minimal {
        if let Some(s) = model.spans.get(&start) {
            return Some(*s);
        }
        if let Some(s) = cone
            .iter()
            .filter(|&&p| bad[&p] && p > start && model.graph.cone(&[p]).contains(&start))
            .find_map(|p| model.spans.get(p))
        {
            return Some(*s);
        }
    }
    None
}

/// Derives everything from the model; errors (inputs that enter nonlinearly) go to
/// `cx`.
pub fn derive(model: &mut Model, cx: &mut Ctxt) -> Derived {
    let n = model.states.len();
    let m = model.inputs.len();
    let state_vars: Vec<Var> = (0..n).map(Var::State).collect();
    let input_vars: Vec<Var> = (0..m).map(Var::Input).collect();
    let f = model.f.clone();

    // h = ∂f/∂u, and the affine check: h must not depend on u.
    let h = tangents(&mut model.graph, &f, &input_vars);
    for (i, row) in h.iter().enumerate() {
        for (j, &hij) in row.iter().enumerate() {
            if model.graph.deps(hij).inputs != 0 {
                let term = nonaffine_term(model, f[i], j).unwrap_or(model.equation_spans[i]);
                let (u, s) = (&model.inputs[j], &model.states[i]);
                cx.error_at(
                    term,
                    format!(
                        "the input `{u}` enters `der({s})` nonlinearly here; FLOP needs plants affine in their \
                         inputs, f = φ(x) + h(x)·u + C. Rewrite the term so that `{u}` appears linearly, or declare \
                         it an actuator, `input {{ {u}: actuator(k = 10.0) }}`, which makes it a state driven \
                         by a new input `{u}_cmd` (thesis eq 85-89)"
                    ),
                );
            }
        }
    }

    // φ + C = f(x, 0); C is the part that depends on no state.
    let mut memo = HashMap::new();
    let zero = model.graph.constant(0.0);
    let unforced: Vec<Id> = f
        .iter()
        .map(|&fi| {
            model.graph.substitute(
                fi,
                &|v| matches!(v, Var::Input(_)).then_some(zero),
                &mut memo,
            )
        })
        .collect();
    let mut phi = Vec::with_capacity(n);
    let mut c = Vec::with_capacity(n);
    for &fi in &unforced {
        let mut terms = Vec::new();
        summands(&model.graph, fi, true, &mut terms);
        let (constant, varying): (Vec<_>, Vec<_>) = terms
            .into_iter()
            .partition(|(_, t)| model.graph.deps(*t).states == 0);
        let ci = resum(&mut model.graph, &constant);
        let pi = if constant.is_empty() {
            fi
        } else {
            resum(&mut model.graph, &varying)
        };
        phi.push(pi);
        c.push(ci);
    }
    let phi_jac = tangents(&mut model.graph, &phi, &state_vars);

    // ∂(h(x) u)/∂x: differentiate hu_i = Σ_j h_ij u_j with u held as a variable.
    let hu: Vec<Id> = h
        .iter()
        .map(|row| {
            let mut acc = model.graph.constant(0.0);
            for (j, &hij) in row.iter().enumerate() {
                let u = model.graph.var(Var::Input(j));
                let t = model.graph.mul(hij, u);
                acc = model.graph.add(acc, t);
            }
            acc
        })
        .collect();
    let hu_jac = tangents(&mut model.graph, &hu, &state_vars);
    let phi_tilde_jac: Vec<Vec<Id>> = phi_jac
        .iter()
        .zip(&hu_jac)
        .map(|(a, b)| {
            a.iter()
                .zip(b)
                .map(|(&x, &y)| model.graph.add(x, y))
                .collect()
        })
        .collect();

    let gamma = tangents(&mut model.graph, &[model.cost.penalty], &state_vars).remove(0);
    let gu_grad = tangents(&mut model.graph, &[model.cost.input_penalty], &input_vars).remove(0);
    let gu_hess = tangents(&mut model.graph, &gu_grad, &input_vars);
    let outputs: Vec<Id> = model.outputs.iter().map(|(_, id)| *id).collect();
    let output_jac = tangents(&mut model.graph, &outputs, &state_vars);

    Derived {
        phi,
        h,
        c,
        phi_jac,
        hu_jac,
        phi_tilde_jac,
        gamma,
        gu_grad,
        gu_hess,
        output_jac,
    }
}
