//! The intermediate representation: a hash-consed arena of scalar expression nodes.
//!
//! Every expression the DSL describes, and every derivative of it, lives in one
//! [`Graph`]. Nodes are stored once (a map from node to [`Id`] makes equal
//! subexpressions share one id, in the manner of `egg`), children always have smaller
//! ids than their parents (so id order is a topological order), and the constructors
//! simplify as they build: constant folding, `0·a`, `1·a`, `a + 0`, `a − a`, `−(−a)`,
//! and a canonical operand order for commutative operators. Nothing downstream ever
//! sees a trivial node.
//!
//! Constants fold through products as CasADi folds them (`4 · (−50 · x)` is
//! `−200 · x`): a negation joins a constant factor (exact); a division by a constant
//! whose reciprocal is exact, a power of two, is a product (`x / 0.5` is `x · 2`, bit for
//! bit); and two constant factors of a product or quotient combine when their product
//! or quotient is exact, so that the folded expression rounds once where the written
//! one rounds twice (the two agree within 2 ulp). Sums are never reassociated: a + (b +
//! c) and (a + b) + c may differ in every digit.

use std::collections::HashMap;

pub use crate::ir::{Cmp, Id, Var};
pub use crate::ops::{Binary, Unary};

/// One node of the arena.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A constant, stored as its bit pattern so that the node is hashable. Always finite,
    /// and `-0.0` is stored as `0.0`.
    Const(u64),
    /// A runtime leaf.
    Var(Var),
    /// `op(a)`.
    Unary(Unary, Id),
    /// `op(a, b)`.
    Binary(Binary, Id, Id),
    /// `a.powi(n)`.
    Powi(Id, i32),
    /// `if lhs cmp rhs { then } else { otherwise }`.
    Select {
        /// The comparison.
        cmp: Cmp,
        /// Left side of the comparison.
        lhs: Id,
        /// Right side of the comparison.
        rhs: Id,
        /// Value when the comparison holds.
        then: Id,
        /// Value otherwise.
        otherwise: Id,
    },
    /// `weight · term`, exactly 0 while `weight` = 0 whatever `term` is, and emitted so
    /// that `term` is not evaluated then: a named penalty term switched off by its
    /// weight, a parameter (`penalty obstacle = w_obs * ..;`).
    Guard {
        /// The weight, a parameter.
        weight: Id,
        /// What it weighs.
        term: Id,
    },
}

impl Node {
    /// The node's children, in order.
    pub fn children(&self) -> Vec<Id> {
        match *self {
            Node::Const(_) | Node::Var(_) => vec![],
            Node::Unary(_, a) | Node::Powi(a, _) => vec![a],
            Node::Binary(_, a, b) => vec![a, b],
            Node::Select {
                lhs,
                rhs,
                then,
                otherwise,
                ..
            } => vec![lhs, rhs, then, otherwise],
            Node::Guard { weight, term } => vec![weight, term],
        }
    }
}

/// Which runtime leaves a node depends on, as bit sets.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Deps {
    /// Bit `i` set: depends on state `i`.
    pub states: u128,
    /// Bit `i` set: depends on input `i`.
    pub inputs: u128,
    /// Bit `i` set: depends on parameter `i`.
    pub params: u128,
}

impl Deps {
    fn union(self, other: Deps) -> Deps {
        Deps {
            states: self.states | other.states,
            inputs: self.inputs | other.inputs,
            params: self.params | other.params,
        }
    }
}

/// The largest number of states, inputs or parameters a plant may declare (the width of
/// the dependency bit sets).
pub const MAX_VARS: usize = 128;

/// The arena of expression nodes.
#[derive(Clone, Debug, Default)]
pub struct Graph {
    nodes: Vec<Node>,
    deps: Vec<Deps>,
    index: HashMap<Node, Id>,
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of nodes in the arena.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the arena is empty.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node stored at `id`.
    pub fn node(&self, id: Id) -> Node {
        self.nodes[id.index()]
    }

    /// The runtime leaves `id` depends on.
    pub fn deps(&self, id: Id) -> Deps {
        self.deps[id.index()]
    }

    /// The value of `id` if it is a constant.
    pub fn as_const(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    fn is_const(&self, id: Id, value: f64) -> bool {
        self.as_const(id) == Some(value)
    }

    fn intern(&mut self, node: Node) -> Id {
        if let Some(&id) = self.index.get(&node) {
            return id;
        }
        let deps = match node {
            Node::Const(_) => Deps::default(),
            Node::Var(Var::State(i)) => Deps {
                states: 1 << i,
                ..Deps::default()
            },
            Node::Var(Var::Input(i)) => Deps {
                inputs: 1 << i,
                ..Deps::default()
            },
            Node::Var(Var::Param(i)) => Deps {
                params: 1 << i,
                ..Deps::default()
            },
            other => other
                .children()
                .into_iter()
                .fold(Deps::default(), |acc, c| acc.union(self.deps(c))),
        };
        let id = Id(self.nodes.len() as u32);
        self.nodes.push(node);
        self.deps.push(deps);
        self.index.insert(node, id);
        id
    }

    /// A constant. Non-finite values are refused by the callers (the lowering rejects
    /// them with an error); here they are stored as NaN-free as given.
    pub fn constant(&mut self, value: f64) -> Id {
        let value = if value == 0.0 { 0.0 } else { value };
        self.intern(Node::Const(value.to_bits()))
    }

    /// A runtime leaf. Indices must be below [`MAX_VARS`].
    pub fn var(&mut self, var: Var) -> Id {
        self.intern(Node::Var(var))
    }

    /// `op(a)`, simplified.
    pub fn unary(&mut self, op: Unary, a: Id) -> Id {
        if let Some(v) = self.as_const(a) {
            let r = (op.rule().value)(v);
            if r.is_finite() {
                return self.constant(r);
            }
        }
        match (op, self.node(a)) {
            (Unary::Neg, Node::Unary(Unary::Neg, inner)) => return inner,
            (Unary::Neg, Node::Binary(Binary::Sub, p, q)) => return self.sub(q, p),
            // −(c·a) = (−c)·a, exactly: the sign joins the constant. (Not −(c/a): 1/d
            // and −1/d would be two divisions where −(1/d) shares one.)
            (Unary::Neg, Node::Binary(Binary::Mul, p, q)) => {
                for (c, x) in [(p, q), (q, p)] {
                    if let Some(c) = self.as_const(c) {
                        let c = self.constant(-c);
                        return self.mul(c, x);
                    }
                }
            }
            (Unary::Abs, Node::Unary(Unary::Abs, _)) => return a,
            (Unary::Abs, Node::Unary(Unary::Neg, inner)) => return self.unary(Unary::Abs, inner),
            _ => {}
        }
        self.intern(Node::Unary(op, a))
    }

    /// `-a`.
    pub fn neg(&mut self, a: Id) -> Id {
        self.unary(Unary::Neg, a)
    }

    /// `a + b`, simplified.
    pub fn add(&mut self, a: Id, b: Id) -> Id {
        if self.is_const(a, 0.0) {
            return b;
        }
        if self.is_const(b, 0.0) {
            return a;
        }
        if let Node::Unary(Unary::Neg, nb) = self.node(b) {
            return self.sub(a, nb);
        }
        if let Node::Unary(Unary::Neg, na) = self.node(a) {
            return self.sub(b, na);
        }
        self.binary(Binary::Add, a, b)
    }

    /// `a - b`, simplified.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        if a == b {
            return self.constant(0.0);
        }
        if self.is_const(b, 0.0) {
            return a;
        }
        if self.is_const(a, 0.0) {
            return self.neg(b);
        }
        if let Node::Unary(Unary::Neg, nb) = self.node(b) {
            return self.add(a, nb);
        }
        self.binary(Binary::Sub, a, b)
    }

    /// `a * b`, simplified; constants fold through products, quotients and negations
    /// (see the module's docs).
    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        if let Some(folded) = self.fold_constant_product(a, b) {
            return folded;
        }
        if self.is_const(a, 0.0) || self.is_const(b, 0.0) {
            return self.constant(0.0);
        }
        if self.is_const(a, 1.0) {
            return b;
        }
        if self.is_const(b, 1.0) {
            return a;
        }
        if self.is_const(a, -1.0) {
            return self.neg(b);
        }
        if self.is_const(b, -1.0) {
            return self.neg(a);
        }
        match (self.node(a), self.node(b)) {
            (Node::Unary(Unary::Neg, na), Node::Unary(Unary::Neg, nb)) => self.mul(na, nb),
            (Node::Unary(Unary::Neg, na), _) => {
                let p = self.mul(na, b);
                self.neg(p)
            }
            (_, Node::Unary(Unary::Neg, nb)) => {
                let p = self.mul(a, nb);
                self.neg(p)
            }
            _ => self.binary(Binary::Mul, a, b),
        }
    }

    /// `a / b`, simplified: a division by a constant whose reciprocal is exact (a power
    /// of two) is a product, and constants fold as in products (see the module's docs).
    pub fn div(&mut self, a: Id, b: Id) -> Id {
        if self.is_const(b, 1.0) {
            return a;
        }
        if self.is_const(b, -1.0) {
            return self.neg(a);
        }
        if let Some(c) = self.as_const(b) {
            // a / c = a · (1/c) bit for bit when 1/c is exact.
            if let Some(r) = exact_quotient(1.0, c) {
                let r = self.constant(r);
                return self.mul(a, r);
            }
            // (c₁·x) / c = (c₁/c)·x when c₁/c is exact.
            if let Node::Binary(Binary::Mul, p, q) = self.node(a) {
                for (k, x) in [(p, q), (q, p)] {
                    if let Some(q) = self.as_const(k).and_then(|k| exact_quotient(k, c)) {
                        let q = self.constant(q);
                        return self.mul(q, x);
                    }
                }
            }
        }
        if let Some(c) = self.as_const(a) {
            // c / (c₂·x) = (c/c₂) / x when c/c₂ is exact.
            if let Node::Binary(Binary::Mul, p, q) = self.node(b) {
                for (k, x) in [(p, q), (q, p)] {
                    if let Some(q) = self.as_const(k).and_then(|k| exact_quotient(c, k)) {
                        let q = self.constant(q);
                        return self.div(q, x);
                    }
                }
            }
        }
        if self.is_const(a, 0.0) && !self.is_const(b, 0.0) {
            return self.constant(0.0);
        }
        self.binary(Binary::Div, a, b)
    }

    /// Constant folding through a product `a · b` with a constant factor c (CasADi
    /// folds the same): c · (−x) = (−c) · x (exact); c₁ · (c₂ · x) = (c₁c₂) · x and
    /// c₁ · (c₂ / x) = (c₁c₂) / x when c₁c₂ is exact and c₂ ≠ 1 (a reciprocal 1/x is
    /// kept, to be shared), c₁ · (x / c₂) = (c₁/c₂) · x when
    /// c₁/c₂ is exact. The folded value rounds once where the written one rounds twice,
    /// so the two agree within 2 ulp; products are never reassociated through a
    /// constant that is not exact, and sums never (a + (b + c) may differ from
    /// (a + b) + c in every digit).
    fn fold_constant_product(&mut self, a: Id, b: Id) -> Option<Id> {
        let (c, x) = match (self.as_const(a), self.as_const(b)) {
            (Some(_), Some(_)) | (None, None) => return None,
            (Some(c), None) => (c, b),
            (None, Some(c)) => (c, a),
        };
        if c == 0.0 || c == 1.0 || c == -1.0 {
            return None;
        }
        match self.node(x) {
            Node::Unary(Unary::Neg, y) => {
                let c = self.constant(-c);
                Some(self.mul(c, y))
            }
            Node::Binary(Binary::Mul, p, q) => [(p, q), (q, p)].into_iter().find_map(|(k, y)| {
                let k = exact_product(c, self.as_const(k)?)?;
                let k = self.constant(k);
                Some(self.mul(k, y))
            }),
            Node::Binary(Binary::Div, p, q) => {
                // Not c · (1/x): a reciprocal is there to be shared (crate::reciprocal).
                let numerator = self.as_const(p).filter(|&p| p != 1.0);
                if let Some(k) = numerator.and_then(|p| exact_product(c, p)) {
                    let k = self.constant(k);
                    return Some(self.div(k, q));
                }
                let k = exact_quotient(c, self.as_const(q)?)?;
                let k = self.constant(k);
                Some(self.mul(k, p))
            }
            _ => None,
        }
    }

    /// `a.powi(n)`, simplified.
    pub fn powi(&mut self, a: Id, n: i32) -> Id {
        match n {
            0 => return self.constant(1.0),
            1 => return a,
            -1 => {
                let one = self.constant(1.0);
                return self.div(one, a);
            }
            _ => {}
        }
        if let Some(v) = self.as_const(a) {
            let r = v.powi(n);
            if r.is_finite() {
                return self.constant(r);
            }
        }
        if let Node::Powi(inner, m) = self.node(a) {
            if let Some(nm) = n.checked_mul(m) {
                return self.powi(inner, nm);
            }
        }
        self.intern(Node::Powi(a, n))
    }

    /// `op(a, b)` for any binary operator, simplified.
    pub fn binary(&mut self, op: Binary, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            let r = (op.rule().value)(x, y);
            if r.is_finite() {
                return self.constant(r);
            }
        }
        // `a + b` and `b + a` are one node: the first spelling seen is kept, so that
        // the emitted code reads in the user's order.
        if op.rule().commutative {
            if let Some(&id) = self.index.get(&Node::Binary(op, b, a)) {
                return id;
            }
        }
        match op {
            Binary::Add if self.is_const(a, 0.0) => return b,
            Binary::Mul if self.is_const(a, 1.0) => return b,
            Binary::Powf => {
                if let Some(e) = self.as_const(b) {
                    if e == e.trunc() && e.abs() <= 64.0 {
                        return self.powi(a, e as i32);
                    }
                }
            }
            _ => {}
        }
        self.intern(Node::Binary(op, a, b))
    }

    /// `if lhs cmp rhs { then } else { otherwise }`, simplified.
    pub fn select(&mut self, cmp: Cmp, lhs: Id, rhs: Id, then: Id, otherwise: Id) -> Id {
        if then == otherwise {
            return then;
        }
        if let (Some(a), Some(b)) = (self.as_const(lhs), self.as_const(rhs)) {
            return if cmp.holds(a, b) { then } else { otherwise };
        }
        self.intern(Node::Select {
            cmp,
            lhs,
            rhs,
            then,
            otherwise,
        })
    }

    /// `weight · term`, guarded ([`Node::Guard`]) when `weight` is a parameter and
    /// `term` is not a constant; a plain product otherwise.
    pub fn guard(&mut self, weight: Id, term: Id) -> Id {
        let is_param = matches!(self.node(weight), Node::Var(Var::Param(_)));
        if !is_param || self.as_const(term).is_some() {
            return self.mul(weight, term);
        }
        self.intern(Node::Guard { weight, term })
    }

    /// Rebuilds `root` with some leaves replaced, through the simplifying constructors.
    /// `memo` carries replacements between calls on the same substitution.
    pub fn substitute(
        &mut self,
        root: Id,
        replace: &dyn Fn(Var) -> Option<Id>,
        memo: &mut HashMap<Id, Id>,
    ) -> Id {
        // Iterative post-order so that deep expressions cannot overflow the stack.
        let mut stack = vec![(root, false)];
        while let Some((id, expanded)) = stack.pop() {
            if memo.contains_key(&id) {
                continue;
            }
            let node = self.node(id);
            if !expanded {
                stack.push((id, true));
                for c in node.children() {
                    if !memo.contains_key(&c) {
                        stack.push((c, false));
                    }
                }
                continue;
            }
            let new = match node {
                Node::Var(v) => replace(v).unwrap_or(id),
                _ => self.rebuild(id, |c| memo[&c]),
            };
            memo.insert(id, new);
        }
        memo[&root]
    }

    /// Node `id` again with each child `c` replaced by `image(c)`, through the
    /// simplifying constructors; `id` itself when no child changes (and for leaves).
    pub fn rebuild(&mut self, id: Id, image: impl Fn(Id) -> Id) -> Id {
        let node = self.node(id);
        if node.children().iter().all(|&c| image(c) == c) {
            return id;
        }
        match node {
            Node::Const(_) | Node::Var(_) => id,
            Node::Unary(op, a) => self.unary(op, image(a)),
            Node::Binary(op, a, b) => self.build_binary(op, image(a), image(b)),
            Node::Powi(a, n) => self.powi(image(a), n),
            Node::Select {
                cmp,
                lhs,
                rhs,
                then,
                otherwise,
            } => self.select(cmp, image(lhs), image(rhs), image(then), image(otherwise)),
            Node::Guard { weight, term } => self.guard(image(weight), image(term)),
        }
    }

    /// `op(a, b)` through the operator's own simplifying constructor.
    pub fn build_binary(&mut self, op: Binary, a: Id, b: Id) -> Id {
        match op {
            Binary::Add => self.add(a, b),
            Binary::Sub => self.sub(a, b),
            Binary::Mul => self.mul(a, b),
            Binary::Div => self.div(a, b),
            _ => self.binary(op, a, b),
        }
    }

    /// All nodes reachable from `roots`, in ascending (topological) order.
    pub fn cone(&self, roots: &[Id]) -> Vec<Id> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<Id> = roots.to_vec();
        while let Some(id) = stack.pop() {
            if seen[id.index()] {
                continue;
            }
            seen[id.index()] = true;
            stack.extend(self.node(id).children());
        }
        seen.iter()
            .enumerate()
            .filter(|(_, s)| **s)
            .map(|(i, _)| Id(i as u32))
            .collect()
    }

    /// Evaluates `roots` numerically, binding leaves with `env`. Used by the tests as
    /// the reference meaning of the IR, and at compile time to fold constant settings.
    pub fn eval(&self, roots: &[Id], env: &dyn Fn(Var) -> f64) -> Vec<f64> {
        let cone = self.cone(roots);
        let mut value: HashMap<Id, f64> = HashMap::with_capacity(cone.len());
        for &id in &cone {
            let v = match self.node(id) {
                Node::Const(bits) => f64::from_bits(bits),
                Node::Var(var) => env(var),
                Node::Unary(op, a) => (op.rule().value)(value[&a]),
                Node::Binary(op, a, b) => (op.rule().value)(value[&a], value[&b]),
                Node::Powi(a, n) => value[&a].powi(n),
                Node::Select {
                    cmp,
                    lhs,
                    rhs,
                    then,
                    otherwise,
                } => {
                    if cmp.holds(value[&lhs], value[&rhs]) {
                        value[&then]
                    } else {
                        value[&otherwise]
                    }
                }
                Node::Guard { weight, term } => {
                    if value[&weight] == 0.0 {
                        0.0
                    } else {
                        value[&weight] * value[&term]
                    }
                }
            };
            value.insert(id, v);
        }
        roots.iter().map(|r| value[r]).collect()
    }

    /// Number of arithmetic operations (every node that is neither a constant nor a
    /// leaf) needed to evaluate `roots` once with full sharing.
    pub fn op_count(&self, roots: &[Id]) -> usize {
        self.cone(roots)
            .into_iter()
            .filter(|&id| !matches!(self.node(id), Node::Const(_) | Node::Var(_)))
            .count()
    }

    /// Number of arithmetic operations to evaluate each of `roots` as a tree, with no
    /// sharing at all (every use of a subexpression evaluates it again): what
    /// [`Graph::op_count`] saves is the effect of hash-consing and named temporaries.
    /// Saturates at `u64::MAX`.
    pub fn tree_op_count(&self, roots: &[Id]) -> u64 {
        let mut size: HashMap<Id, u64> = HashMap::new();
        for id in self.cone(roots) {
            let node = self.node(id);
            let own = u64::from(!matches!(node, Node::Const(_) | Node::Var(_)));
            let total = node
                .children()
                .iter()
                .fold(own, |acc, c| acc.saturating_add(size[c]));
            size.insert(id, total);
        }
        roots
            .iter()
            .fold(0u64, |acc, r| acc.saturating_add(size[r]))
    }
}

/// a · b when it is exact (no rounding) and a normal, non-zero finite number.
fn exact_product(a: f64, b: f64) -> Option<f64> {
    let p = a * b;
    (p.is_normal() && a.mul_add(b, -p) == 0.0).then_some(p)
}

/// a / b when it is exact (q · b = a with no rounding) and a normal, non-zero finite
/// number.
fn exact_quotient(a: f64, b: f64) -> Option<f64> {
    let q = a / b;
    (q.is_normal() && q.mul_add(b, -a) == 0.0).then_some(q)
}

/// The constructors the operators' derivative rules build with ([`crate::ops`]), the
/// simplifying ones of the arena.
impl crate::ops::Build for Graph {
    fn constant(&mut self, value: f64) -> Id {
        Graph::constant(self, value)
    }
    fn as_const(&self, id: Id) -> Option<f64> {
        Graph::as_const(self, id)
    }
    fn unary(&mut self, op: Unary, a: Id) -> Id {
        Graph::unary(self, op, a)
    }
    fn binary(&mut self, op: Binary, a: Id, b: Id) -> Id {
        Graph::binary(self, op, a, b)
    }
    fn neg(&mut self, a: Id) -> Id {
        Graph::neg(self, a)
    }
    fn add(&mut self, a: Id, b: Id) -> Id {
        Graph::add(self, a, b)
    }
    fn sub(&mut self, a: Id, b: Id) -> Id {
        Graph::sub(self, a, b)
    }
    fn mul(&mut self, a: Id, b: Id) -> Id {
        Graph::mul(self, a, b)
    }
    fn div(&mut self, a: Id, b: Id) -> Id {
        Graph::div(self, a, b)
    }
    fn powi(&mut self, a: Id, n: i32) -> Id {
        Graph::powi(self, a, n)
    }
    fn select(&mut self, cmp: Cmp, lhs: Id, rhs: Id, then: Id, otherwise: Id) -> Id {
        Graph::select(self, cmp, lhs, rhs, then, otherwise)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tree_counts_repeat_what_sharing_counts_once() {
        let mut g = Graph::new();
        let x = g.var(Var::State(0));
        let s = g.unary(Unary::Sin, x);
        let sq = g.mul(s, s); // sin(x)·sin(x): two sines as a tree, one shared
        let r = g.add(sq, s);
        assert_eq!(g.op_count(&[r]), 3);
        assert_eq!(g.tree_op_count(&[r]), 5);
        assert_eq!(g.tree_op_count(&[r, s]), 6);
    }

    #[test]
    fn identities_simplify_at_construction() {
        let mut g = Graph::new();
        let x = g.var(Var::State(0));
        let zero = g.constant(0.0);
        let one = g.constant(1.0);
        assert_eq!(g.add(x, zero), x);
        assert_eq!(g.mul(one, x), x);
        assert_eq!(g.mul(x, zero), zero);
        assert_eq!(g.sub(x, x), zero);
        let n = g.neg(x);
        assert_eq!(g.neg(n), x);
        let two = g.constant(2.0);
        let three = g.constant(3.0);
        let six = g.mul(two, three);
        assert_eq!(g.as_const(six), Some(6.0));
    }

    #[test]
    fn constants_fold_through_products_quotients_and_signs() {
        let mut g = Graph::new();
        let x = g.var(Var::State(0));
        let c = |g: &mut Graph, v: f64| g.constant(v);
        let (four, m50, half, three) = (
            c(&mut g, 4.0),
            c(&mut g, -50.0),
            c(&mut g, 0.5),
            c(&mut g, 3.0),
        );
        // 4 · (−50 · x) = −200 · x.
        let inner = g.mul(m50, x);
        let folded = g.mul(four, inner);
        let m200 = c(&mut g, -200.0);
        assert_eq!(g.node(folded), Node::Binary(Binary::Mul, m200, x));
        // x / 0.5 = x · 2, exactly; x / 3 stays a division (1/3 is not exact).
        let two = c(&mut g, 2.0);
        let by_half = g.div(x, half);
        assert_eq!(g.node(by_half), Node::Binary(Binary::Mul, x, two));
        assert!(matches!(g.div(x, three), id if g.node(id) == Node::Binary(Binary::Div, x, three)));
        // Signs join the constant: 3 · (−x) = −3 · x = −(3 · x).
        let nx = g.neg(x);
        let a = g.mul(three, nx);
        let m3 = c(&mut g, -3.0);
        assert_eq!(g.node(a), Node::Binary(Binary::Mul, m3, x));
        let b = g.mul(three, x);
        assert_eq!(g.neg(b), a);
        // 3 · (0.1 · x) is not folded: 0.3 is not 3 × 0.1 exactly.
        let tenth = c(&mut g, 0.1);
        let t = g.mul(tenth, x);
        let kept = g.mul(three, t);
        assert_eq!(g.node(kept), Node::Binary(Binary::Mul, three, t));
        // Values agree with the unfolded evaluation (here exactly).
        let env = |_: Var| 0.7;
        assert_eq!(g.eval(&[folded], &env)[0], 4.0 * (-50.0 * 0.7));
        assert_eq!(g.eval(&[by_half], &env)[0], 0.7 / 0.5);
    }

    /// The distance in units in the last place between two finite f64 of one sign.
    fn ulps(a: f64, b: f64) -> u64 {
        assert_eq!(a.is_sign_negative(), b.is_sign_negative(), "{a} {b}");
        a.to_bits().abs_diff(b.to_bits())
    }

    /// The folded product rounds once where the written one rounds twice: within 2 ulp
    /// of it (the claim of `fold_constant_product`), checked at 2 ulp over exact
    /// constant products and quotients and a spread of x (issue 37, item 13).
    #[test]
    fn folded_products_are_within_two_ulp_of_the_written_ones() {
        let mut state = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let (mut folded_count, mut worst) = (0, 0);
        for _ in 0..20_000 {
            // Constants whose product and quotient are exact: few-bit mantissas,
            // powers of two apart.
            let c1 = ((next() % 63) as f64 - 31.0) * 2f64.powi((next() % 9) as i32 - 4);
            let c2 = ((next() % 15) as f64 + 1.0) * 2f64.powi((next() % 9) as i32 - 4);
            if c1 == 0.0 || c1.abs() == 1.0 {
                continue;
            }
            let x = f64::from_bits(0x3FF0_0000_0000_0000 | (next() >> 12))
                * 2f64.powi((next() % 61) as i32 - 30);
            let mut g = Graph::new();
            let v = g.var(Var::State(0));
            let k1 = g.constant(c1);
            let k2 = g.constant(c2);
            let env = |_: Var| x;
            for (written, built) in [
                (c1 * (c2 * x), {
                    let inner = g.mul(k2, v);
                    g.mul(k1, inner)
                }),
                (c1 * (x / c2), {
                    let inner = g.div(v, k2);
                    g.mul(k1, inner)
                }),
            ] {
                let value = g.eval(&[built], &env)[0];
                if matches!(g.node(built), Node::Binary(Binary::Mul, a, _) if g.as_const(a).is_some_and(|c| c != c1))
                    || matches!(g.node(built), Node::Binary(Binary::Mul, _, b) if g.as_const(b).is_some_and(|c| c != c1))
                {
                    folded_count += 1;
                }
                let d = ulps(value, written);
                worst = worst.max(d);
                assert!(
                    d <= 2,
                    "{c1} · ({c2} ∘ {x}): {value} against {written}, {d} ulp"
                );
            }
        }
        assert!(
            folded_count > 10_000,
            "only {folded_count} products were folded"
        );
        println!("{folded_count} folded products, the worst {worst} ulp from the written");
    }

    #[test]
    fn equal_subexpressions_share_one_node() {
        let mut g = Graph::new();
        let x = g.var(Var::State(0));
        let y = g.var(Var::State(1));
        let a = g.add(x, y);
        let b = g.add(y, x);
        assert_eq!(a, b);
        let s1 = g.unary(Unary::Sin, a);
        let s2 = g.unary(Unary::Sin, b);
        assert_eq!(s1, s2);
    }

    #[test]
    fn non_finite_constants_are_not_folded() {
        let mut g = Graph::new();
        let zero = g.constant(0.0);
        let l = g.unary(Unary::Ln, zero);
        assert!(g.as_const(l).is_none());
    }

    #[test]
    fn dependencies_propagate() {
        let mut g = Graph::new();
        let x = g.var(Var::State(3));
        let u = g.var(Var::Input(1));
        let p = g.mul(x, u);
        assert_eq!(g.deps(p).states, 1 << 3);
        assert_eq!(g.deps(p).inputs, 1 << 1);
    }
}
