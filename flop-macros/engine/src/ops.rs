//! The one table of operators: every function and arithmetic operator of the DSL,
//! declared once with its name, arity, value rule (how constants fold and how the IR
//! evaluates), derivative rule, emitted form and the kinks of its rule, in the manner
//! of egg's `define_language!` and JAX's `defjvp` beside each primitive.
//!
//! Adding a function of one or two arguments is one entry in one of the two
//! `operators!` lists below ([`UNARY`], [`BINARY`]): lowering ([`function`]), constant folding
//! ([`crate::graph`]), differentiation ([`crate::diff`]), emission ([`crate::emit`]),
//! the list in the error messages and the property test's generator all read it.
//! `powi`, `min` and `max` are functions of the DSL built from other nodes (a power
//! with an integer literal, a selection); they have rows in [`SPECIAL`].

use crate::ir::{Cmp, Id};

/// The graph constructors a derivative rule builds with, simplifying as they build:
/// the arena [`crate::graph::Graph`] implements them. A trait, so that the table of
/// operators needs the arena's constructors but not the arena, which names the
/// operators in its nodes.
pub trait Build {
    /// A constant.
    fn constant(&mut self, value: f64) -> Id;
    /// The value of `id` if it is a constant.
    fn as_const(&self, id: Id) -> Option<f64>;
    /// `op(a)`.
    fn unary(&mut self, op: Unary, a: Id) -> Id;
    /// `op(a, b)`.
    fn binary(&mut self, op: Binary, a: Id, b: Id) -> Id;
    /// `-a`.
    fn neg(&mut self, a: Id) -> Id;
    /// `a + b`.
    fn add(&mut self, a: Id, b: Id) -> Id;
    /// `a - b`.
    fn sub(&mut self, a: Id, b: Id) -> Id;
    /// `a * b`.
    fn mul(&mut self, a: Id, b: Id) -> Id;
    /// `a / b`.
    fn div(&mut self, a: Id, b: Id) -> Id;
    /// `a.powi(n)`.
    fn powi(&mut self, a: Id, n: i32) -> Id;
    /// `if lhs cmp rhs { then } else { otherwise }`.
    fn select(&mut self, cmp: Cmp, lhs: Id, rhs: Id, then: Id, otherwise: Id) -> Id;
}

/// Operator precedence of an emitted expression, loosest first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Prec {
    /// `a + b`, `a - b`.
    Sum,
    /// `a * b`, `a / b`.
    Product,
    /// `-a`.
    Prefix,
    /// A name, a literal, a call or a parenthesised expression.
    Atom,
}

impl Prec {
    /// The next tighter precedence: what the right operand of a left-associative
    /// operator of this precedence needs so as not to be parenthesised.
    pub fn tighter(self) -> Prec {
        match self {
            Prec::Sum => Prec::Product,
            Prec::Product => Prec::Prefix,
            Prec::Prefix | Prec::Atom => Prec::Atom,
        }
    }
}

/// How an operator is written in the generated code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Form {
    /// `-a`.
    Prefix(char),
    /// `a + b`: the operator character and its precedence (left-associative).
    Infix(char, Prec),
    /// `a.name()` or `a.name(b)`: `f64`'s method of the rule's name.
    Method,
}

/// The derivative rule of a function of one argument: d op(a) from `a`, the node
/// op(a) itself (`this`, reused where the derivative contains the function's value, as
/// exp's does) and the argument's tangent `da` (never the constant 0).
pub type UnaryTangent = fn(g: &mut dyn Build, a: Id, this: Id, da: Id) -> Id;

/// The derivative rule of a function of two arguments: d op(a, b) from the arguments,
/// the node itself and the arguments' tangents (either may be the constant 0).
pub type BinaryTangent = fn(g: &mut dyn Build, a: Id, b: Id, this: Id, da: Id, db: Id) -> Id;

/// One function of one argument.
pub struct UnaryRule {
    /// The operator.
    pub op: Unary,
    /// Its name in the DSL and as `f64`'s method.
    pub name: &'static str,
    /// Whether the DSL offers it as a function (`neg` is written `-a`).
    pub callable: bool,
    /// Its value, with `f64`'s semantics.
    pub value: fn(f64) -> f64,
    /// Its derivative rule.
    pub tangent: UnaryTangent,
    /// How it is written.
    pub form: Form,
    /// Where the rule is not the classical derivative, and what it gives there.
    pub kink: Option<&'static str>,
}

/// One function of two arguments.
pub struct BinaryRule {
    /// The operator.
    pub op: Binary,
    /// Its name in the DSL and as `f64`'s method (`a.atan2(b)` is atan2(a, b)).
    pub name: &'static str,
    /// Whether the DSL offers it as a function (`+ - * /` are operators).
    pub callable: bool,
    /// Whether op(a, b) = op(b, a): the graph stores one of the two spellings.
    pub commutative: bool,
    /// Its value, with `f64`'s semantics.
    pub value: fn(f64, f64) -> f64,
    /// Its derivative rule.
    pub tangent: BinaryTangent,
    /// How it is written.
    pub form: Form,
    /// Where the rule is not the classical derivative, and what it gives there.
    pub kink: Option<&'static str>,
}

/// Declares the operators of one arity: the enum and its table, in one list, so that
/// the two cannot disagree (the enum's discriminant is the row's index).
macro_rules! operators {
    (
        $(#[$meta:meta])*
        pub enum $Enum:ident in $TABLE:ident of $Rule:ident;
        $( $(#[$doc:meta])* $Variant:ident { $($field:ident: $value:expr),* $(,)? } )*
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum $Enum {
            $( $(#[$doc])* $Variant, )*
        }

        #[doc = concat!("Every [`", stringify!($Enum), "`] operator's rule, indexed by the operator.")]
        pub static $TABLE: &[$Rule] = &[ $( $Rule { op: $Enum::$Variant, $($field: $value),* }, )* ];

        impl $Enum {
            /// The operator's row of the table.
            pub fn rule(self) -> &'static $Rule {
                &$TABLE[self as usize]
            }
        }
    };
}

operators! {
    /// Functions of one argument.
    pub enum Unary in UNARY of UnaryRule;
    /// `-a`.
    Neg {
        name: "neg", callable: false, value: |a| -a, form: Form::Prefix('-'), kink: None,
        tangent: |g, _, _, da| g.neg(da),
    }
    /// `a.sin()`.
    Sin {
        name: "sin", callable: true, value: f64::sin, form: Form::Method, kink: None,
        tangent: |g, a, _, da| {
            let f = g.unary(Unary::Cos, a);
            g.mul(f, da)
        },
    }
    /// `a.cos()`.
    Cos {
        name: "cos", callable: true, value: f64::cos, form: Form::Method, kink: None,
        tangent: |g, a, _, da| {
            let s = g.unary(Unary::Sin, a);
            let f = g.neg(s);
            g.mul(f, da)
        },
    }
    /// `a.tan()`: d tan a = (1 + tan² a) da.
    Tan {
        name: "tan", callable: true, value: f64::tan, form: Form::Method, kink: None,
        tangent: |g, _, this, da| {
            let one = g.constant(1.0);
            let t2 = g.powi(this, 2);
            let f = g.add(one, t2);
            g.mul(f, da)
        },
    }
    /// `a.asin()`: d asin a = da / sqrt(1 − a²).
    Asin {
        name: "asin", callable: true, value: f64::asin, form: Form::Method, kink: None,
        tangent: |g, a, _, da| {
            let s = one_minus_square_root(g, a);
            g.div(da, s)
        },
    }
    /// `a.acos()`: d acos a = −da / sqrt(1 − a²).
    Acos {
        name: "acos", callable: true, value: f64::acos, form: Form::Method, kink: None,
        tangent: |g, a, _, da| {
            let s = one_minus_square_root(g, a);
            let q = g.div(da, s);
            g.neg(q)
        },
    }
    /// `a.atan()`: d atan a = da / (1 + a²).
    Atan {
        name: "atan", callable: true, value: f64::atan, form: Form::Method, kink: None,
        tangent: |g, a, _, da| {
            let one = g.constant(1.0);
            let a2 = g.powi(a, 2);
            let r = g.add(one, a2);
            g.div(da, r)
        },
    }
    /// `a.sinh()`.
    Sinh {
        name: "sinh", callable: true, value: f64::sinh, form: Form::Method, kink: None,
        tangent: |g, a, _, da| {
            let f = g.unary(Unary::Cosh, a);
            g.mul(f, da)
        },
    }
    /// `a.cosh()`.
    Cosh {
        name: "cosh", callable: true, value: f64::cosh, form: Form::Method, kink: None,
        tangent: |g, a, _, da| {
            let f = g.unary(Unary::Sinh, a);
            g.mul(f, da)
        },
    }
    /// `a.tanh()`: d tanh a = (1 − tanh² a) da.
    Tanh {
        name: "tanh", callable: true, value: f64::tanh, form: Form::Method, kink: None,
        tangent: |g, _, this, da| {
            let one = g.constant(1.0);
            let t2 = g.powi(this, 2);
            let f = g.sub(one, t2);
            g.mul(f, da)
        },
    }
    /// `a.exp()`.
    Exp {
        name: "exp", callable: true, value: f64::exp, form: Form::Method, kink: None,
        tangent: |g, _, this, da| g.mul(this, da),
    }
    /// `a.ln()`, the natural logarithm.
    Ln {
        name: "ln", callable: true, value: f64::ln, form: Form::Method, kink: None,
        tangent: |g, a, _, da| g.div(da, a),
    }
    /// `a.sqrt()`: d sqrt a = da / (2 sqrt a).
    Sqrt {
        name: "sqrt", callable: true, value: f64::sqrt, form: Form::Method,
        kink: Some("a = 0: 0 where da = 0 there (a norm `(x*x + y*y).sqrt()` at the origin, \
                    as `hypot`), else da/0 = ±∞, the one-sided derivative"),
        tangent: |g, a, this, da| {
            let two = g.constant(2.0);
            let d = g.mul(two, this);
            let q = g.div(da, d);
            // if a > 0 { q } else if |da| > 0 { q } else { 0 }
            let zero = g.constant(0.0);
            let size = g.unary(Unary::Abs, da);
            let at_zero = g.select(Cmp::Gt, size, zero, q, zero);
            g.select(Cmp::Gt, a, zero, q, at_zero)
        },
    }
    /// `a.abs()`.
    Abs {
        name: "abs", callable: true, value: f64::abs, form: Form::Method,
        kink: Some("a = 0: signum(a), 1 at +0 and −1 at −0: a one-sided derivative (x·|x| \
                    comes out right, 0)"),
        tangent: |g, a, _, da| {
            let f = g.unary(Unary::Signum, a);
            g.mul(f, da)
        },
    }
    /// `a.signum()`.
    Signum {
        name: "signum", callable: true, value: f64::signum, form: Form::Method,
        kink: Some("a = 0: derivative 0, as everywhere else"),
        tangent: |g, _, _, _| g.constant(0.0),
    }
}

/// sqrt(1 − a²), the denominator of asin's and acos's derivatives.
fn one_minus_square_root(g: &mut dyn Build, a: Id) -> Id {
    let one = g.constant(1.0);
    let a2 = g.powi(a, 2);
    let r = g.sub(one, a2);
    g.unary(Unary::Sqrt, r)
}

operators! {
    /// Functions of two arguments.
    pub enum Binary in BINARY of BinaryRule;
    /// `a + b`.
    Add {
        name: "add", callable: false, commutative: true, value: |a, b| a + b,
        form: Form::Infix('+', Prec::Sum), kink: None,
        tangent: |g, _, _, _, da, db| g.add(da, db),
    }
    /// `a - b`.
    Sub {
        name: "sub", callable: false, commutative: false, value: |a, b| a - b,
        form: Form::Infix('-', Prec::Sum), kink: None,
        tangent: |g, _, _, _, da, db| g.sub(da, db),
    }
    /// `a * b`.
    Mul {
        name: "mul", callable: false, commutative: true, value: |a, b| a * b,
        form: Form::Infix('*', Prec::Product), kink: None,
        tangent: |g, a, b, _, da, db| {
            let l = g.mul(da, b);
            let r = g.mul(a, db);
            g.add(l, r)
        },
    }
    /// `a / b`: d(a/b) = (da − (a/b) db) / b.
    Div {
        name: "div", callable: false, commutative: false, value: |a, b| a / b,
        form: Form::Infix('/', Prec::Product),
        kink: Some("b = 0: the value itself is not finite, and neither is the derivative"),
        tangent: |g, _, b, this, da, db| {
            let r = g.mul(this, db);
            let n = g.sub(da, r);
            g.div(n, b)
        },
    }
    /// `a.powf(b)`.
    Powf {
        name: "powf", callable: true, commutative: false, value: f64::powf,
        form: Form::Method,
        kink: Some("a = 0: b a^(b−1) da, and 0 where da = 0 there (as sqrt: \
                    `(x*x + y*y).powf(0.5)` at the origin); with an exponent that varies, \
                    the limit for b > 0 (a^b ln a → 0)"),
        tangent: |g, a, b, this, da, db| {
            // d(a^b) = b a^(b−1) da for constant b; valid for a ≤ 0 too.
            let constant_exponent = |g: &mut dyn Build| {
                let one = g.constant(1.0);
                let bm1 = g.sub(b, one);
                let p = g.binary(Binary::Powf, a, bm1);
                let f = g.mul(b, p);
                g.mul(f, da)
            };
            // At a = 0 an exponent in (0, 1) makes a^(b−1) infinite, and ∞ · 0 is NaN
            // where da = 0 there: 0 instead, sqrt's rule (issue 37, item 9).
            let zero_where_da_is = |g: &mut dyn Build, q| {
                let zero = g.constant(0.0);
                let size = g.unary(Unary::Abs, da);
                g.select(Cmp::Gt, size, zero, q, zero)
            };
            // (Below 0 the value itself is infinite at a = 0: nothing to mend.)
            match (g.as_const(db), g.as_const(b)) {
                (Some(_), Some(0.0)) => return g.constant(0.0),
                (Some(_), Some(exponent)) if !(exponent > 0.0 && exponent < 1.0) => {
                    return constant_exponent(g)
                }
                (Some(0.0), _) => {
                    let q = constant_exponent(g);
                    let at_zero = zero_where_da_is(g, q);
                    let zero = g.constant(0.0);
                    return g.select(Cmp::Gt, a, zero, q, at_zero);
                }
                _ => {}
            }
            // d(a^b) = a^b (b da / a + ln a db) for a > 0; at a = 0 (0/0 and 0·ln 0)
            // its limit for b > 0, b a^(b−1) da.
            let l = g.unary(Unary::Ln, a);
            let r = g.mul(l, db);
            let q = g.mul(b, da);
            let q = g.div(q, a);
            let s = g.add(q, r);
            let general = g.mul(this, s);
            let at_zero = constant_exponent(g);
            let at_zero = zero_where_da_is(g, at_zero);
            let zero = g.constant(0.0);
            g.select(Cmp::Gt, a, zero, general, at_zero)
        },
    }
    /// `y.atan2(x)`, the first operand being y: d atan2(y, x) = (x dy − y dx) / (x² + y²).
    Atan2 {
        name: "atan2", callable: true, commutative: false, value: f64::atan2,
        form: Form::Method,
        kink: Some("the origin: partials 0 (atan2 has no limit there; 0 makes products that \
                    vanish to second order, lift ∝ v² f(α), come out right)"),
        tangent: |g, a, b, _, da, db| {
            let l = g.mul(b, da);
            let r = g.mul(a, db);
            let n = g.sub(l, r);
            let y2 = g.powi(a, 2);
            let x2 = g.powi(b, 2);
            let d = g.add(y2, x2);
            let q = g.div(n, d);
            let zero = g.constant(0.0);
            g.select(Cmp::Gt, d, zero, q, zero)
        },
    }
    /// `a.hypot(b)`: d hypot(a, b) = (a da + b db) / hypot(a, b).
    Hypot {
        name: "hypot", callable: true, commutative: true, value: f64::hypot,
        form: Form::Method,
        kink: Some("the origin: partials 0 (the cone has no derivative; 0 makes products \
                    with a factor that vanishes there, tanh(v)·hypot(v, w), come out right)"),
        tangent: |g, a, b, this, da, db| {
            let l = g.mul(a, da);
            let r = g.mul(b, db);
            let n = g.add(l, r);
            let q = g.div(n, this);
            let zero = g.constant(0.0);
            g.select(Cmp::Gt, this, zero, q, zero)
        },
    }
}

/// What a function of the DSL builds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Function {
    /// A node of a [`Unary`] operator.
    Unary(Unary),
    /// A node of a [`Binary`] operator.
    Binary(Binary),
    /// `a.powi(n)` with an integer literal n: a power node.
    Powi,
    /// `a.min(b)`: `if a < b { a } else { b }`.
    Min,
    /// `a.max(b)`: `if a > b { a } else { b }`.
    Max,
}

/// A function of the DSL that is not one operator of the tables above.
pub struct SpecialRule {
    /// Its name.
    pub name: &'static str,
    /// What it builds.
    pub function: Function,
    /// Where its derivative is not the classical one, and what it gives there.
    pub kink: Option<&'static str>,
}

/// The DSL's functions built from other nodes.
pub static SPECIAL: &[SpecialRule] = &[
    SpecialRule {
        name: "powi",
        function: Function::Powi,
        kink: None,
    },
    SpecialRule {
        name: "min",
        function: Function::Min,
        kink: Some("a = b: the derivative of b"),
    },
    SpecialRule {
        name: "max",
        function: Function::Max,
        kink: Some("a = b: the derivative of b"),
    },
];

/// One function the DSL accepts, as the lowering and the error messages see it.
#[derive(Clone, Copy, Debug)]
pub struct FunctionInfo {
    /// Its name, `a.name(..)` or `name(a, ..)`.
    pub name: &'static str,
    /// Its number of arguments, the receiver of a method call included.
    pub arity: usize,
    /// What it builds.
    pub function: Function,
    /// Where its derivative is not the classical one, and what it gives there.
    pub kink: Option<&'static str>,
}

/// Every function the DSL accepts: those of one argument, then of two, then `powi`,
/// `min` and `max`.
pub fn functions() -> impl Iterator<Item = FunctionInfo> {
    let unary = UNARY.iter().filter(|r| r.callable).map(|r| FunctionInfo {
        name: r.name,
        arity: 1,
        function: Function::Unary(r.op),
        kink: r.kink,
    });
    let binary = BINARY.iter().filter(|r| r.callable).map(|r| FunctionInfo {
        name: r.name,
        arity: 2,
        function: Function::Binary(r.op),
        kink: r.kink,
    });
    let special = SPECIAL.iter().map(|r| FunctionInfo {
        name: r.name,
        arity: 2,
        function: r.function,
        kink: r.kink,
    });
    unary.chain(binary).chain(special)
}

/// The DSL function called `name`.
pub fn function(name: &str) -> Option<FunctionInfo> {
    functions().find(|f| f.name == name)
}

/// The names of every function, space-separated, for error messages.
pub fn function_names() -> String {
    functions().map(|f| f.name).collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_row_sits_at_its_operator_index() {
        for (i, r) in UNARY.iter().enumerate() {
            assert_eq!(r.op as usize, i, "{}", r.name);
        }
        for (i, r) in BINARY.iter().enumerate() {
            assert_eq!(r.op as usize, i, "{}", r.name);
        }
    }

    #[test]
    fn every_kink_is_documented_in_the_dsl_reference() {
        let docs = include_str!("../../../docs/dsl.md");
        let table = &docs[docs.find("- **Kinks.**").expect("a Kinks section")..];
        let table = &table[..table.find("\n- **").unwrap_or(table.len())];
        for f in functions().filter(|f| f.kink.is_some()) {
            assert!(
                table.contains(&format!("`{}", f.name)),
                "`{}` is not in the table",
                f.name
            );
        }
    }

    #[test]
    fn function_names_are_unique_and_found() {
        let names: Vec<&str> = functions().map(|f| f.name).collect();
        let mut sorted = names.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len());
        assert!(function("hypot").is_some_and(|f| f.arity == 2));
        assert!(function("neg").is_none() && function("add").is_none());
    }
}
