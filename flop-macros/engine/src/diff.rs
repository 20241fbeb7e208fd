//! Forward-mode differentiation on the symbolic graph.
//!
//! Each node carries, besides its value (the node itself), one tangent per seeded
//! variable; the tangent of a node is built from its children's tangents by the chain
//! rule, through the simplifying constructors of [`Graph`]. This is exactly what a
//! dual-number library does at run time (`num-dual`'s `DualVec`), but run once, at
//! compile time, on expressions: zero tangents are known structurally and vanish, and
//! equal tangent expressions share one node with everything else.

use crate::graph::{Binary, Graph, Id, Node, Unary, Var};

/// The tangents of `roots` with respect to `seeds`: `result[r][s]` is
/// ∂ `roots[r]` / ∂ `seeds[s]` as a node of `graph`.
pub fn tangents(graph: &mut Graph, roots: &[Id], seeds: &[Var]) -> Vec<Vec<Id>> {
    let k = seeds.len();
    let zero = graph.constant(0.0);
    let one = graph.constant(1.0);
    let cone = graph.cone(roots);
    // `None` is the zero tangent, by far the most common one.
    let mut tangent: std::collections::HashMap<Id, Option<Vec<Id>>> = Default::default();
    let mut seeded_mask = crate::graph::Deps::default();
    for v in seeds {
        match *v {
            Var::State(i) => seeded_mask.states |= 1 << i,
            Var::Input(i) => seeded_mask.inputs |= 1 << i,
            Var::Param(i) => seeded_mask.params |= 1 << i,
        }
    }
    for &id in &cone {
        let d = graph.deps(id);
        let touches = d.states & seeded_mask.states != 0
            || d.inputs & seeded_mask.inputs != 0
            || d.params & seeded_mask.params != 0;
        if !touches {
            tangent.insert(id, None);
            continue;
        }
        let get = |t: &std::collections::HashMap<Id, Option<Vec<Id>>>, c: Id, s: usize| {
            t[&c].as_ref().map_or(zero, |v| v[s])
        };
        let node = graph.node(id);
        let mut out = Vec::with_capacity(k);
        for (s, &seed) in seeds.iter().enumerate() {
            let t = match node {
                Node::Const(_) => zero,
                Node::Var(v) => {
                    if v == seed {
                        one
                    } else {
                        zero
                    }
                }
                Node::Unary(op, a) => {
                    let da = get(&tangent, a, s);
                    unary_tangent(graph, op, id, a, da)
                }
                Node::Binary(op, a, b) => {
                    let da = get(&tangent, a, s);
                    let db = get(&tangent, b, s);
                    binary_tangent(graph, op, id, a, b, da, db)
                }
                Node::Powi(a, n) => {
                    let da = get(&tangent, a, s);
                    if da == zero {
                        zero
                    } else {
                        let p = graph.powi(a, n - 1);
                        let c = graph.constant(f64::from(n));
                        let f = graph.mul(c, p);
                        graph.mul(f, da)
                    }
                }
                Node::Select {
                    cmp,
                    lhs,
                    rhs,
                    then,
                    otherwise,
                } => {
                    let dt = get(&tangent, then, s);
                    let de = get(&tangent, otherwise, s);
                    graph.select(cmp, lhs, rhs, dt, de)
                }
            };
            out.push(t);
        }
        let all_zero = out.iter().all(|&t| t == zero);
        tangent.insert(id, if all_zero { None } else { Some(out) });
    }
    roots
        .iter()
        .map(|r| tangent[r].clone().unwrap_or_else(|| vec![zero; k]))
        .collect()
}

/// d(op(a)) given da; `this` is the node op(a) itself, reused where the derivative
/// contains the function's own value (exp, tan, tanh, sqrt).
fn unary_tangent(g: &mut Graph, op: Unary, this: Id, a: Id, da: Id) -> Id {
    if g.as_const(da) == Some(0.0) {
        return da;
    }
    let one = g.constant(1.0);
    let factor = match op {
        Unary::Neg => return g.neg(da),
        Unary::Sin => g.unary(Unary::Cos, a),
        Unary::Cos => {
            let s = g.unary(Unary::Sin, a);
            g.neg(s)
        }
        // d tan a = (1 + tan² a) da
        Unary::Tan => {
            let t2 = g.powi(this, 2);
            g.add(one, t2)
        }
        // d asin a = da / sqrt(1 − a²)
        Unary::Asin | Unary::Acos => {
            let a2 = g.powi(a, 2);
            let r = g.sub(one, a2);
            let s = g.unary(Unary::Sqrt, r);
            let q = g.div(da, s);
            return if op == Unary::Asin { q } else { g.neg(q) };
        }
        // d atan a = da / (1 + a²)
        Unary::Atan => {
            let a2 = g.powi(a, 2);
            let r = g.add(one, a2);
            return g.div(da, r);
        }
        Unary::Sinh => g.unary(Unary::Cosh, a),
        Unary::Cosh => g.unary(Unary::Sinh, a),
        // d tanh a = (1 − tanh² a) da
        Unary::Tanh => {
            let t2 = g.powi(this, 2);
            g.sub(one, t2)
        }
        Unary::Exp => this,
        Unary::Ln => return g.div(da, a),
        // d sqrt a = da / (2 sqrt a)
        Unary::Sqrt => {
            let two = g.constant(2.0);
            let d = g.mul(two, this);
            return g.div(da, d);
        }
        Unary::Abs => g.unary(Unary::Signum, a),
        Unary::Signum => return g.constant(0.0),
    };
    g.mul(factor, da)
}

/// d(op(a, b)) given da and db; `this` is the node op(a, b) itself.
fn binary_tangent(g: &mut Graph, op: Binary, this: Id, a: Id, b: Id, da: Id, db: Id) -> Id {
    let zero = g.constant(0.0);
    match op {
        Binary::Add => g.add(da, db),
        Binary::Sub => g.sub(da, db),
        Binary::Mul => {
            let l = g.mul(da, b);
            let r = g.mul(a, db);
            g.add(l, r)
        }
        // d(a/b) = (da − (a/b) db) / b
        Binary::Div => {
            let r = g.mul(this, db);
            let n = g.sub(da, r);
            g.div(n, b)
        }
        Binary::Powf => {
            if db == zero {
                // d(a^b) = b a^(b−1) da for constant b; valid for a ≤ 0 too.
                let one = g.constant(1.0);
                let bm1 = g.sub(b, one);
                let p = g.binary(Binary::Powf, a, bm1);
                let f = g.mul(b, p);
                g.mul(f, da)
            } else {
                // d(a^b) = a^b (b da / a + ln a db)
                let l = g.unary(Unary::Ln, a);
                let r = g.mul(l, db);
                let q = g.mul(b, da);
                let q = g.div(q, a);
                let s = g.add(q, r);
                g.mul(this, s)
            }
        }
        // d atan2(y, x) = (x dy − y dx) / (x² + y²)
        Binary::Atan2 => {
            let l = g.mul(b, da);
            let r = g.mul(a, db);
            let n = g.sub(l, r);
            let y2 = g.powi(a, 2);
            let x2 = g.powi(b, 2);
            let d = g.add(y2, x2);
            g.div(n, d)
        }
        // d hypot(a, b) = (a da + b db) / hypot(a, b)
        Binary::Hypot => {
            let l = g.mul(a, da);
            let r = g.mul(b, db);
            let n = g.add(l, r);
            g.div(n, this)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivative_of_product_of_sin() {
        let mut g = Graph::new();
        let x = g.var(Var::State(0));
        let y = g.var(Var::State(1));
        let s = g.unary(Unary::Sin, x);
        let f = g.mul(s, y);
        let d = tangents(&mut g, &[f], &[Var::State(0), Var::State(1)]);
        let env = |v: Var| match v {
            Var::State(0) => 0.3,
            Var::State(1) => 2.0,
            _ => 0.0,
        };
        let vals = g.eval(&d[0], &env);
        assert!((vals[0] - 2.0 * 0.3f64.cos()).abs() < 1e-15);
        assert!((vals[1] - 0.3f64.sin()).abs() < 1e-15);
    }

    #[test]
    fn independent_variables_have_structurally_zero_tangents() {
        let mut g = Graph::new();
        let x = g.var(Var::State(0));
        let p = g.var(Var::Param(0));
        let f = g.mul(x, p);
        let d = tangents(&mut g, &[f], &[Var::State(1), Var::Input(0)]);
        assert!(d[0].iter().all(|&t| g.as_const(t) == Some(0.0)));
    }
}
