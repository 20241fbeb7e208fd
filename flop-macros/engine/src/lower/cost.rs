//! The `cost` block: the target, the weights Q, S and R (sizes, symmetry,
//! definiteness), Δτ > 0, and the penalties g(x) and g(u) with the names each may use.

use proc_macro2::Span;
use syn::{Expr, Ident};

use super::scope::{Context, Declared};
use super::text::text_of;
use super::{CostModel, Lowerer};
use crate::ast::{CostDef, MatrixDef};

/// Lowers the cost block of a plant with `states` (the first `declared_states` of them
/// declared, the rest actuators) and `m` inputs.
pub(super) fn lower_cost(
    lw: &mut Lowerer,
    c: &CostDef,
    declared: &Declared,
    states: &[Ident],
    declared_states: usize,
    m: usize,
) -> CostModel {
    let n = states.len();
    let target = lower_target(lw, c, states);
    // With actuators, Q and S may cover the declared states only (the actuator states
    // then get weight 0) or all states.
    let state_dim = |m: &Option<MatrixDef>| match m.as_ref().map(|d| matrix_size(&d.value)) {
        Some(Some(k)) if k == declared_states && k != n => declared_states,
        _ => n,
    };
    let (q, q_ok) = lw.matrix(c.q.as_ref(), state_dim(&c.q), "Q", c.span, true);
    let (s, s_ok) = lw.matrix(c.s.as_ref(), state_dim(&c.s), "S", c.span, false);
    let pad = |m: Vec<Vec<f64>>| {
        let mut out = vec![vec![0.0; n]; n];
        for (i, row) in m.into_iter().enumerate() {
            for (j, v) in row.into_iter().enumerate() {
                out[i][j] = v;
            }
        }
        out
    };
    let (q, s) = (pad(q), pad(s));
    let (r, r_ok) = lw.matrix(c.r.as_ref(), m, "R", c.span, true);
    for (key, mat, def, ok) in [("Q", &q, &c.q, q_ok), ("S", &s, &c.s, s_ok)] {
        if let (Some(d), true) = (def, ok) {
            if mat.iter().enumerate().any(|(i, row)| row[i] < 0.0) {
                lw.error_at(
                    &d.value,
                    format!(
                        "`{key}` must be positive semi-definite; its diagonal has a negative entry"
                    ),
                );
            }
        }
    }
    if let (Some(d), true) = (&c.r, r_ok) {
        if m > 0 && !positive_definite(&r) {
            lw.error_at(
                &d.value,
                "`R` must be positive definite (for `diag(..)`: every entry > 0)",
            );
        }
    }
    let dtau = lower_dtau(lw, c);
    lw.scope = declared.base.clone();
    lw.context = Context::CostLet;
    for (name, value) in &c.lets {
        let id = lw.expr(value);
        lw.bind_let(declared, name, id);
    }
    let zero = lw.graph.constant(0.0);
    lw.context = Context::Penalty;
    let penalty = c.penalty.as_ref().map_or(zero, |(e, _)| lw.expr(e));
    lw.context = Context::InputPenalty;
    let input_penalty = c.input_penalty.as_ref().map_or(zero, |(e, _)| lw.expr(e));
    CostModel {
        target,
        q,
        s,
        r,
        dtau,
        penalty,
        input_penalty,
        penalty_text: c.penalty.as_ref().map(|(_, t)| text_of(t)),
        input_penalty_text: c.input_penalty.as_ref().map(|(_, t)| text_of(t)),
    }
}

/// x_T: the states named in `target`, 0 for the others.
fn lower_target(lw: &mut Lowerer, c: &CostDef, states: &[Ident]) -> Vec<f64> {
    let mut target = vec![0.0; states.len()];
    let mut seen = vec![false; states.len()];
    for (name, value) in &c.target {
        let v = lw.constant(value, &format!("the target of `{name}`"));
        match states.iter().position(|s| s == name) {
            None => {
                lw.error(
                    name.span(),
                    format!("`{name}` is not a state; `target` gives values for states"),
                );
            }
            Some(i) if seen[i] => {
                lw.error(
                    name.span(),
                    format!("the target of `{name}` is given twice"),
                );
            }
            Some(i) => {
                seen[i] = true;
                target[i] = v;
            }
        }
    }
    target
}

/// Δτ > 0.
fn lower_dtau(lw: &mut Lowerer, c: &CostDef) -> f64 {
    match &c.dtau {
        None => {
            lw.error(
                c.span,
                "the cost has no `dtau`; add `dtau = 0.1;` (the FLOP horizon Δτ > 0, G = −I/Δτ)",
            );
            1.0
        }
        Some(e) => {
            let before = lw.cx.count();
            let v = lw.constant(e, "`dtau`");
            if lw.cx.count() > before {
                // Already reported (not a number): no second error about its value.
            } else if !(v > 0.0) {
                lw.error_at(e, format!("`dtau` must be > 0, found {v}"));
            } else if !(1.0 / v).is_finite() {
                lw.error_at(
                    e,
                    format!("`dtau` = {v:e} is too small: 1/dtau, the gain of G = −I/Δτ, overflows an f64; take dtau ≥ 1e-300"),
                );
            }
            v
        }
    }
}

impl Lowerer<'_> {
    /// The matrix `m` as numbers; zero when absent. The flag says whether it was given
    /// and well formed (so that checks of its values are meaningful).
    fn matrix(
        &mut self,
        m: Option<&MatrixDef>,
        dim: usize,
        what: &str,
        cost_span: Span,
        required: bool,
    ) -> (Vec<Vec<f64>>, bool) {
        let before = self.cx.count();
        let out = self.matrix_entries(m, dim, what, cost_span, required);
        (out, m.is_some() && self.cx.count() == before)
    }

    fn matrix_entries(
        &mut self,
        m: Option<&MatrixDef>,
        dim: usize,
        what: &str,
        cost_span: Span,
        required: bool,
    ) -> Vec<Vec<f64>> {
        let zero = vec![vec![0.0; dim]; dim];
        let Some(m) = m else {
            if required {
                let example = vec!["1.0"; dim].join(", ");
                self.error(
                    cost_span,
                    format!("the cost has no `{what}`; add `{what} = diag({example});`"),
                );
            }
            return zero;
        };
        let key = m.key.to_string();
        match &m.value {
            Expr::Call(c) if matches!(&*c.func, Expr::Path(p) if p.path.is_ident("diag")) => {
                if c.args.len() != dim {
                    self.error_at(
                        c,
                        format!(
                            "`{key}` needs {dim} diagonal entries (one per {what_dim}), found {}",
                            c.args.len(),
                            what_dim = dim_name(what)
                        ),
                    );
                    return zero;
                }
                let mut out = zero;
                for (k, a) in c.args.iter().enumerate() {
                    out[k][k] = self.constant(a, &format!("an entry of `{key}`"));
                }
                out
            }
            Expr::Array(rows) => {
                if rows.elems.len() != dim {
                    self.error_at(
                        rows,
                        format!(
                            "`{key}` must be {dim}×{dim} (one row per {}), found {} rows",
                            dim_name(what),
                            rows.elems.len()
                        ),
                    );
                    return zero;
                }
                let mut out = zero;
                for (i, row) in rows.elems.iter().enumerate() {
                    let Expr::Array(row) = row else {
                        self.error_at(row, format!("each row of `{key}` is an array `[a, b, ..]`"));
                        continue;
                    };
                    if row.elems.len() != dim {
                        self.error_at(
                            row,
                            format!(
                                "each row of `{key}` needs {dim} entries, found {}",
                                row.elems.len()
                            ),
                        );
                        continue;
                    }
                    for (j, a) in row.elems.iter().enumerate() {
                        out[i][j] = self.constant(a, &format!("an entry of `{key}`"));
                    }
                }
                for i in 0..dim {
                    for j in 0..i {
                        if out[i][j] != out[j][i] {
                            self.error_at(
                                &m.value,
                                format!("`{key}` must be symmetric, but entry ({i}, {j}) is {} and ({j}, {i}) is {}", out[i][j], out[j][i]),
                            );
                            return out;
                        }
                    }
                }
                out
            }
            other => {
                self.error_at(
                    other,
                    format!("`{key}` takes `diag(a, b, ..)` or a full matrix `[[a, b], [c, d]]`"),
                );
                zero
            }
        }
    }
}

/// The size a matrix expression declares: entries of `diag(..)`, rows of `[[..]]`.
fn matrix_size(e: &Expr) -> Option<usize> {
    match e {
        Expr::Call(c) => Some(c.args.len()),
        Expr::Array(a) => Some(a.elems.len()),
        _ => None,
    }
}

fn dim_name(what: &str) -> &'static str {
    if what == "R" {
        "input"
    } else {
        "state"
    }
}

/// Whether `m` is positive definite, by an attempted Cholesky factorisation.
fn positive_definite(m: &[Vec<f64>]) -> bool {
    let n = m.len();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                let d = m[i][i] - s;
                if !(d > 0.0) {
                    return false;
                }
                l[i][i] = d.sqrt();
            } else {
                l[i][j] = (m[i][j] - s) / l[j][j];
            }
        }
    }
    true
}
