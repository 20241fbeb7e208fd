//! Lowering: resolves names, checks the plant's declarations, and turns every DSL
//! expression into nodes of the [`Graph`].
//!
//! Errors are collected, not thrown: lowering goes on after a mistake (the faulty
//! expression becomes the constant 0) so that the user sees every error of the
//! invocation at once, each pointing at their own tokens.

use std::collections::HashMap;

use proc_macro2::Span;
use quote::ToTokens;
use syn::spanned::Spanned;
use syn::{BinOp, Expr, Ident, Lit, UnOp};

use crate::ast::{CostDef, DynStmt, MatrixDef, PlantDef};
use crate::graph::{Binary, Cmp, Graph, Id, Unary, Var, MAX_VARS};

/// The plant after lowering: declarations, equations as graph nodes, and the cost
/// settings as numbers.
pub struct Model {
    /// Outer attributes of the invocation (doc comments).
    pub attrs: Vec<syn::Attribute>,
    /// Visibility of the generated items.
    pub vis: syn::Visibility,
    /// The plant's type name.
    pub name: Ident,
    /// Parameters and their default values.
    pub params: Vec<(Ident, f64)>,
    /// State names, in order.
    pub states: Vec<Ident>,
    /// Whether each state is an angle (`theta: angle`), in state order.
    pub angles: Vec<bool>,
    /// Input names, in order.
    pub inputs: Vec<Ident>,
    /// The expression graph.
    pub graph: Graph,
    /// f_i(x, u, p) for each state, in state order.
    pub f: Vec<Id>,
    /// The source text of each `der(..) = ..` equation, in state order.
    pub equations: Vec<String>,
    /// The tokens of each `der(..)` statement's right side, in state order.
    pub equation_spans: Vec<proc_macro2::TokenStream>,
    /// Names given by the user's `let`s, used to name temporaries.
    pub hints: HashMap<Id, String>,
    /// The first source span each node came from, to point errors at terms.
    pub spans: HashMap<Id, proc_macro2::TokenStream>,
    /// The cost settings.
    pub cost: CostModel,
}

/// The `cost` block, lowered.
pub struct CostModel {
    /// x_T.
    pub target: Vec<f64>,
    /// Q, row-major n × n.
    pub q: Vec<Vec<f64>>,
    /// S, row-major n × n (zero when not given).
    pub s: Vec<Vec<f64>>,
    /// R, row-major m × m.
    pub r: Vec<Vec<f64>>,
    /// Δτ.
    pub dtau: f64,
    /// g(x), the constant 0 when not given.
    pub penalty: Id,
    /// g(u), the constant 0 when not given.
    pub input_penalty: Id,
    /// Source text of the penalties, for the doc comments.
    pub penalty_text: Option<String>,
    /// Source text of the input penalty.
    pub input_penalty_text: Option<String>,
}

/// The plant's sizes: all states, the declared ones (before actuators), inputs.
#[derive(Clone, Copy)]
struct Dims {
    n: usize,
    declared_states: usize,
    m: usize,
}

/// An input declared as an actuator, after lowering.
struct Actuator {
    /// Its state index.
    state: usize,
    /// The index of its command input.
    input: usize,
    /// The index of its rate parameter.
    param: usize,
}

/// What a name stands for.
#[derive(Clone, Copy)]
enum Binding {
    State(usize),
    Input(usize),
    Param(usize),
    Let(Id),
}

/// Where an expression sits, which decides the names it may use.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Context {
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
}

/// The largest |n| accepted in `powi(n)`.
const MAX_POWI: i32 = 1024;

/// Names must be plain identifiers: a raw identifier (`r#type`) would become a Rust
/// keyword in the generated code.
fn check_plain(errors: &mut Vec<syn::Error>, name: &Ident) {
    if name.to_string().starts_with("r#") {
        errors.push(syn::Error::new(
            name.span(),
            "raw identifiers are not supported here; choose a name that is not a Rust keyword",
        ));
    }
}

const FUNCTIONS: &str = "sin cos tan asin acos atan atan2 sinh cosh tanh exp ln sqrt abs powi powf hypot signum min max";

struct Lowerer<'a> {
    graph: Graph,
    errors: &'a mut Vec<syn::Error>,
    scope: HashMap<String, Binding>,
    spans: HashMap<Id, proc_macro2::TokenStream>,
    hints: HashMap<Id, String>,
    states: Vec<Ident>,
    /// `der(state)` values defined so far.
    ders: Vec<Option<Id>>,
    context: Context,
}

/// The source text of an expression on one line, spaced as a person would write it
/// (for the doc comments of the generated code).
fn text_of(e: &Expr) -> String {
    use proc_macro2::{Delimiter, TokenTree};
    fn walk(tokens: proc_macro2::TokenStream, out: &mut String) {
        // `prev_operand`: the previous token ends an operand, so a following `-` is
        // binary and a following `(` is a call.
        let mut prev_operand = false;
        let mut after_dot = false;
        for tt in tokens {
            match tt {
                TokenTree::Ident(i) => {
                    if !out.is_empty() && !after_dot && !out.ends_with(['(', ' ', '-']) {
                        out.push(' ');
                    }
                    out.push_str(&i.to_string());
                    prev_operand = true;
                    after_dot = false;
                }
                TokenTree::Literal(l) => {
                    if !out.is_empty() && !out.ends_with(['(', ' ', '-', '.']) {
                        out.push(' ');
                    }
                    out.push_str(&l.to_string());
                    prev_operand = true;
                    after_dot = false;
                }
                TokenTree::Punct(p) => {
                    let c = p.as_char();
                    match c {
                        '.' => {
                            out.push('.');
                            after_dot = true;
                        }
                        ',' => out.push(','),
                        '-' if !prev_operand => {
                            if !out.is_empty() && !out.ends_with(['(', ' ']) {
                                out.push(' ');
                            }
                            out.push('-');
                        }
                        _ => {
                            if !out.ends_with(' ') && !out.is_empty() {
                                out.push(' ');
                            }
                            out.push(c);
                            if p.spacing() == proc_macro2::Spacing::Alone {
                                out.push(' ');
                            }
                        }
                    }
                    prev_operand = false;
                }
                TokenTree::Group(g) => {
                    let (open, close) = match g.delimiter() {
                        Delimiter::Parenthesis => ('(', ')'),
                        Delimiter::Bracket => ('[', ']'),
                        Delimiter::Brace => ('{', '}'),
                        Delimiter::None => (' ', ' '),
                    };
                    if !prev_operand && !out.is_empty() && !out.ends_with(['(', ' ', '-']) {
                        out.push(' ');
                    }
                    out.push(open);
                    walk(g.stream(), out);
                    out.push(close);
                    prev_operand = true;
                    after_dot = false;
                }
            }
        }
    }
    let mut out = String::new();
    walk(quote::quote!(#e), &mut out);
    out.split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .replace("( ", "(")
        .replace(" )", ")")
        .replace(" ,", ",")
        .replace(",", ", ")
        .replace(",  ", ", ")
}

impl Lowerer<'_> {
    fn error(&mut self, span: Span, message: impl std::fmt::Display) -> Id {
        self.errors.push(syn::Error::new(span, message));
        self.graph.constant(0.0)
    }

    /// An error spanning all of `tokens` (on stable Rust, `syn::Error::new_spanned`
    /// is the way to cover more than the first token).
    fn error_at<T: quote::ToTokens>(&mut self, tokens: &T, message: impl std::fmt::Display) -> Id {
        self.errors.push(syn::Error::new_spanned(tokens, message));
        self.graph.constant(0.0)
    }

    fn noted(&mut self, id: Id, source: &Expr) -> Id {
        self.spans
            .entry(id)
            .or_insert_with(|| source.to_token_stream());
        id
    }

    fn lookup(&mut self, ident: &Ident) -> Id {
        let name = ident.to_string();
        let span = ident.span();
        let binding = self.scope.get(&name).copied();
        let ctx = self.context;
        let Some(binding) = binding else {
            return match name.as_str() {
                "PI" => self.graph.constant(std::f64::consts::PI),
                "E" => self.graph.constant(std::f64::consts::E),
                _ => {
                    let mut known: Vec<&String> = self.scope.keys().collect();
                    known.sort();
                    let hint = if ctx == Context::Constant {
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

    fn literal(&mut self, lit: &Lit) -> Id {
        let value = match lit {
            Lit::Float(f) => match f.suffix() {
                "" | "f64" => f.base10_parse::<f64>().ok(),
                _ => None,
            },
            Lit::Int(i) => match i.suffix() {
                "" | "f64" => i.base10_parse::<f64>().ok(),
                _ => None,
            },
            _ => {
                return self.error(lit.span(), "expected a number");
            }
        };
        match value {
            Some(v) if v.is_finite() => self.graph.constant(v),
            Some(_) => self.error(lit.span(), "this number does not fit in an f64"),
            None => self.error(
                lit.span(),
                "expected an f64 number, without a type suffix other than `f64`",
            ),
        }
    }

    fn expr(&mut self, e: &Expr) -> Id {
        let id = match e {
            Expr::Lit(l) => self.literal(&l.lit),
            Expr::Paren(p) => self.expr(&p.expr),
            Expr::Group(g) => self.expr(&g.expr),
            Expr::Path(p) => match p.path.get_ident() {
                Some(ident) if p.qself.is_none() => self.lookup(ident),
                _ => self.error_at(&e, "expected a name declared in `params`, `state`, `input` or a `let`"),
            },
            Expr::Unary(u) => match u.op {
                UnOp::Neg(_) => {
                    let a = self.expr(&u.expr);
                    self.graph.neg(a)
                }
                _ => self.error(u.op.span(), "only unary minus is supported here"),
            },
            Expr::Binary(b) => self.binary(b),
            Expr::MethodCall(m) => {
                if m.turbofish.is_some() {
                    return self.error_at(&m.turbofish, "type arguments are not supported here");
                }
                let mut args: Vec<&Expr> = vec![&m.receiver];
                args.extend(m.args.iter());
                self.call(&m.method, &args, e)
            }
            Expr::Call(c) => {
                let Expr::Path(p) = &*c.func else {
                    return self.error_at(&c.func, "expected a function name");
                };
                let Some(ident) = p.path.get_ident() else {
                    return self.error_at(
                        &c.func,
                        format!("expected a plain function name; supported functions: {FUNCTIONS}"),
                    );
                };
                if ident == "der" {
                    return self.der_reference(c);
                }
                let args: Vec<&Expr> = c.args.iter().collect();
                self.call(ident, &args, e)
            }
            Expr::If(i) => self.conditional(i),
            Expr::Block(b) if b.block.stmts.len() == 1 => match &b.block.stmts[0] {
                syn::Stmt::Expr(inner, None) => self.expr(inner),
                _ => self.error_at(&e, "a block must hold one expression"),
            },
            _ => self.error_at(
                &e,
                "unsupported expression; use numbers, names, `+ - * /`, unary minus, the functions \
                 (`sin cos .. powi`) and `if a < b { .. } else { .. }`",
            ),
        };
        self.noted(id, e)
    }

    fn binary(&mut self, b: &syn::ExprBinary) -> Id {
        let op = match b.op {
            BinOp::Add(_) => Binary::Add,
            BinOp::Sub(_) => Binary::Sub,
            BinOp::Mul(_) => Binary::Mul,
            BinOp::Div(_) => Binary::Div,
            BinOp::BitXor(_) => {
                return self.error(
                    b.op.span(),
                    "`^` is bitwise XOR in Rust, not a power (and `a * b ^ 2` would parse as `(a * b) ^ 2`); \
                     write `b.powi(2)` for an integer power or `b.powf(y)` for a real one",
                )
            }
            BinOp::Lt(_) | BinOp::Le(_) | BinOp::Gt(_) | BinOp::Ge(_) => {
                return self.error(
                    b.op.span(),
                    "a comparison has no value here; use it as an `if` condition: `if a < b { .. } else { .. }`",
                )
            }
            _ => {
                return self.error(
                    b.op.span(),
                    "unsupported operator; flop expressions use `+`, `-`, `*` and `/`",
                )
            }
        };
        let l = self.expr(&b.left);
        let r = self.expr(&b.right);
        self.graph.build_binary(op, l, r)
    }

    fn der_reference(&mut self, c: &syn::ExprCall) -> Id {
        if self.context != Context::Dynamics {
            return self.error_at(&c, "`der(..)` is only available in `dynamics`");
        }
        let name = match (c.args.len(), c.args.first()) {
            (1, Some(Expr::Path(p))) => p.path.get_ident().cloned(),
            _ => None,
        };
        let Some(name) = name else {
            return self.error_at(&c, "`der(..)` takes one state name, as in `der(v)`");
        };
        match self.states.iter().position(|s| *s == name) {
            None => self.error(name.span(), format!("`{name}` is not a state, so `der({name})` is not defined")),
            Some(i) => match self.ders[i] {
                Some(id) => id,
                None => self.error_at(
                    &c,
                    format!("`der({name})` is used before it is defined; move `der({name}) = ..;` above this line"),
                ),
            },
        }
    }

    fn call(&mut self, name: &Ident, args: &[&Expr], whole: &Expr) -> Id {
        let fname = name.to_string();
        let unary = match fname.as_str() {
            "sin" => Some(Unary::Sin),
            "cos" => Some(Unary::Cos),
            "tan" => Some(Unary::Tan),
            "asin" => Some(Unary::Asin),
            "acos" => Some(Unary::Acos),
            "atan" => Some(Unary::Atan),
            "sinh" => Some(Unary::Sinh),
            "cosh" => Some(Unary::Cosh),
            "tanh" => Some(Unary::Tanh),
            "exp" => Some(Unary::Exp),
            "ln" => Some(Unary::Ln),
            "sqrt" => Some(Unary::Sqrt),
            "abs" => Some(Unary::Abs),
            "signum" => Some(Unary::Signum),
            _ => None,
        };
        let arity = match fname.as_str() {
            _ if unary.is_some() => 1,
            "atan2" | "hypot" | "powf" | "powi" | "min" | "max" => 2,
            other => {
                let hint = match other {
                    "log" => " (the natural logarithm is `ln`)".to_string(),
                    "pow" => " (write `a.powi(2)` or `a.powf(y)`)".to_string(),
                    "sq" | "square" => " (write `a.powi(2)`)".to_string(),
                    _ => String::new(),
                };
                return self.error(
                    name.span(),
                    format!(
                        "unsupported function `{other}`{hint}; supported functions: {FUNCTIONS}"
                    ),
                );
            }
        };
        if args.len() != arity {
            let form = if arity == 1 {
                format!("`a.{fname}()` or `{fname}(a)`")
            } else {
                format!("`a.{fname}(b)` or `{fname}(a, b)`")
            };
            return self.error_at(
                whole,
                format!("`{fname}` takes {arity} argument(s): write {form}"),
            );
        }
        if fname == "powi" {
            let a = self.expr(args[0]);
            return match integer_literal(args[1]) {
                Some(n) if n.abs() <= MAX_POWI => self.graph.powi(a, n),
                Some(_) => self.error_at(
                    &args[1],
                    format!("`powi` exponents are limited to ±{MAX_POWI}; use `powf` for larger ones"),
                ),
                None => self.error_at(
                    &args[1],
                    "`powi` takes an integer literal exponent, as in `a.powi(2)`; use `powf` for a real exponent",
                ),
            };
        }
        let a = self.expr(args[0]);
        if let Some(op) = unary {
            return self.graph.unary(op, a);
        }
        let b = self.expr(args[1]);
        match fname.as_str() {
            "atan2" => self.graph.binary(Binary::Atan2, a, b),
            "hypot" => self.graph.binary(Binary::Hypot, a, b),
            "powf" => self.graph.binary(Binary::Powf, a, b),
            "min" => self.graph.select(Cmp::Lt, a, b, a, b),
            _ => self.graph.select(Cmp::Gt, a, b, a, b),
        }
    }

    fn conditional(&mut self, i: &syn::ExprIf) -> Id {
        let (cmp, l, r) = match &*i.cond {
            Expr::Binary(b) => {
                let cmp = match b.op {
                    BinOp::Lt(_) => Some(Cmp::Lt),
                    BinOp::Le(_) => Some(Cmp::Le),
                    BinOp::Gt(_) => Some(Cmp::Gt),
                    BinOp::Ge(_) => Some(Cmp::Ge),
                    _ => None,
                };
                match cmp {
                    Some(cmp) => {
                        let l = self.expr(&b.left);
                        let r = self.expr(&b.right);
                        (cmp, l, r)
                    }
                    None => {
                        return self.error_at(
                            &i.cond,
                            "an `if` condition must be one comparison: `<`, `<=`, `>` or `>=`",
                        )
                    }
                }
            }
            other => {
                return self.error_at(
                    &other,
                    "an `if` condition must be one comparison: `<`, `<=`, `>` or `>=`",
                )
            }
        };
        let then = match i.then_branch.stmts.as_slice() {
            [syn::Stmt::Expr(e, None)] => self.expr(e),
            _ => {
                return self.error_at(
                    &i.then_branch,
                    "each branch of an `if` must hold one expression",
                )
            }
        };
        let Some((_, otherwise)) = &i.else_branch else {
            return self.error(
                i.if_token.span,
                "an `if` needs an `else` branch: both branches give the value",
            );
        };
        let otherwise = self.expr(otherwise);
        self.graph.select(cmp, l, r, then, otherwise)
    }

    fn constant(&mut self, e: &Expr, what: &str) -> f64 {
        let saved = std::mem::replace(&mut self.context, Context::Constant);
        let scope = std::mem::take(&mut self.scope);
        let before = self.errors.len();
        let id = self.expr(e);
        self.scope = scope;
        self.context = saved;
        match self.graph.as_const(id) {
            Some(v) => v,
            None => {
                if self.errors.len() == before {
                    self.error_at(&e, format!("{what} must be a finite number"));
                }
                0.0
            }
        }
    }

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
        let before = self.errors.len();
        let out = self.matrix_entries(m, dim, what, cost_span, required);
        (out, m.is_some() && self.errors.len() == before)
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
                        &c,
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
                        &rows,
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
                        self.error_at(
                            &row,
                            format!("each row of `{key}` is an array `[a, b, ..]`"),
                        );
                        continue;
                    };
                    if row.elems.len() != dim {
                        self.error_at(
                            &row,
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
                    &other,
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

fn integer_literal(e: &Expr) -> Option<i32> {
    match e {
        Expr::Lit(syn::ExprLit {
            lit: Lit::Int(i), ..
        }) => i.base10_parse::<i32>().ok(),
        Expr::Unary(syn::ExprUnary {
            op: UnOp::Neg(_),
            expr,
            ..
        }) => integer_literal(expr).and_then(|n| n.checked_neg()),
        Expr::Paren(p) => integer_literal(&p.expr),
        Expr::Group(g) => integer_literal(&g.expr),
        _ => None,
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

/// Lowers a parsed plant. Errors are appended to `errors`; the model is returned
/// whenever the declarations were usable enough to build one.
pub fn lower(def: PlantDef, errors: &mut Vec<syn::Error>) -> Option<Model> {
    let mut lw = Lowerer {
        graph: Graph::new(),
        errors,
        scope: HashMap::new(),
        spans: HashMap::new(),
        hints: HashMap::new(),
        states: Vec::new(),
        ders: Vec::new(),
        context: Context::Constant,
    };

    // Parameters: defaults are folded to numbers.
    let mut params = Vec::new();
    for p in &def.params {
        let v = lw.constant(&p.default, &format!("the default of `{}`", p.name));
        params.push((p.name.clone(), v));
    }
    let states = match &def.states {
        None => {
            lw.error(def.span, "the plant has no `state { .. }` section; declare its states, as in `state { x, v }`");
            Vec::new()
        }
        Some((span, s)) if s.is_empty() => {
            lw.error(
                *span,
                "the plant needs at least one state, as in `state { x, v }`",
            );
            Vec::new()
        }
        Some((_, s)) => s.clone(),
    };
    let inputs = match &def.inputs {
        None => {
            lw.error(def.span, "the plant has no `input { .. }` section; declare its inputs, as in `input { force }`");
            Vec::new()
        }
        Some((span, s)) if s.is_empty() => {
            lw.error(
                *span,
                "the plant needs at least one input, as in `input { force }`",
            );
            Vec::new()
        }
        Some((_, s)) => s.clone(),
    };
    // Actuators (thesis eq 85-89): the input becomes a state, driven by a new input
    // `<name>_cmd` through der(name) = name_k · (name_cmd − name).
    let (mut states, mut inputs) = (states, inputs);
    let declared_states = states.len();
    let mut actuators = Vec::new();
    for act in &def.actuators {
        let k = lw.constant(
            &act.k,
            &format!("the rate `k` of the actuator `{}`", act.input),
        );
        if !(k > 0.0) {
            lw.error_at(&act.k, format!("an actuator's rate must be > 0, found {k}"));
        }
        let Some(j) = inputs.iter().position(|i| *i == act.input) else {
            continue;
        };
        let k_name = quote::format_ident!("{}_k", act.input, span = act.input.span());
        let cmd = quote::format_ident!("{}_cmd", act.input, span = act.input.span());
        params.push((k_name, k));
        actuators.push(Actuator {
            state: states.len(),
            input: j,
            param: params.len() - 1,
        });
        states.push(act.input.clone());
        inputs[j] = cmd;
    }
    for (what, list) in [("states", &states), ("inputs", &inputs)] {
        if list.len() > MAX_VARS {
            lw.error(def.span, format!("at most {MAX_VARS} {what} are supported"));
            return None;
        }
    }
    if params.len() > MAX_VARS {
        lw.error(def.span, format!("at most {MAX_VARS} params are supported"));
        return None;
    }
    // Declared names: one namespace for params, states and inputs.
    let mut declared: HashMap<String, &'static str> = HashMap::new();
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
    let mut bindings = Vec::new();
    for (name, kind, binding) in all {
        check_plain(lw.errors, name);
        let key = name.to_string();
        if let Some(prev) = declared.get(&key) {
            let prev = *prev;
            bindings.push((name.clone(), None));
            lw.errors.push(syn::Error::new(
                name.span(),
                format!("`{key}` is already declared as a {prev}; give this {kind} another name"),
            ));
        } else {
            declared.insert(key, kind);
            bindings.push((name.clone(), Some(binding)));
        }
    }
    if !lw.errors.is_empty() && (states.is_empty() || inputs.is_empty()) {
        return None;
    }
    let base_scope: HashMap<String, Binding> = bindings
        .into_iter()
        .filter_map(|(n, b)| b.map(|b| (n.to_string(), b)))
        .collect();

    // Dynamics.
    lw.states = states.clone();
    lw.ders = vec![None; states.len()];
    lw.scope = base_scope.clone();
    lw.context = Context::Dynamics;
    let mut equations = vec![String::new(); states.len()];
    let mut equation_spans = vec![def.name.to_token_stream(); states.len()];
    for a in &actuators {
        let q = lw.graph.var(Var::State(a.state));
        let cmd = lw.graph.var(Var::Input(a.input));
        let k = lw.graph.var(Var::Param(a.param));
        let lag = lw.graph.sub(cmd, q);
        let rate = lw.graph.mul(k, lag);
        lw.ders[a.state] = Some(rate);
        let (name, cmd_name, k_name) = (&states[a.state], &inputs[a.input], &params[a.param].0);
        equations[a.state] = format!("der({name}) = {k_name} * ({cmd_name} - {name})   (actuator)");
        equation_spans[a.state] = name.to_token_stream();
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
                    DynStmt::Let { name, value } => {
                        let id = lw.expr(value);
                        bind_let(&mut lw, &declared, name, id);
                    }
                    DynStmt::Der { state, value } => {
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
                            Some(i) if lw.ders[i].is_some() => {
                                lw.error(
                                    state.span(),
                                    format!("`der({state})` is defined twice; keep one equation"),
                                );
                            }
                            Some(i) => {
                                lw.ders[i] = Some(id);
                                equations[i] = format!("der({state}) = {}", text_of(value));
                                equation_spans[i] = value.to_token_stream();
                                if !matches!(
                                    lw.graph.node(id),
                                    crate::graph::Node::Var(_) | crate::graph::Node::Const(_)
                                ) {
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
    let f: Vec<Id> = lw.ders.iter().map(|d| d.unwrap_or(missing)).collect();

    // Cost.
    let n = states.len();
    let m = inputs.len();
    let zero = lw.graph.constant(0.0);
    let cost = match &def.cost {
        None => {
            lw.error(
                def.span,
                format!(
                    "the plant has no `cost {{ .. }}` block; add at least `cost {{ Q = diag({}); R = diag({}); dtau = 0.1; }}`",
                    vec!["1.0"; n.max(1)].join(", "),
                    vec!["1.0"; m.max(1)].join(", ")
                ),
            );
            None
        }
        Some(c) => Some(lower_cost(
            &mut lw,
            c,
            &base_scope,
            &declared,
            &states,
            Dims {
                n,
                declared_states,
                m,
            },
        )),
    };
    let cost = cost.unwrap_or(CostModel {
        target: vec![0.0; n],
        q: vec![vec![0.0; n]; n],
        s: vec![vec![0.0; n]; n],
        r: vec![vec![0.0; m]; m],
        dtau: 1.0,
        penalty: zero,
        input_penalty: zero,
        penalty_text: None,
        input_penalty_text: None,
    });

    let angles = states.iter().map(|s| def.angles.contains(s)).collect();
    Some(Model {
        angles,
        attrs: def.attrs,
        vis: def.vis,
        name: def.name,
        params,
        states,
        inputs,
        graph: lw.graph,
        f,
        equations,
        equation_spans,
        hints: lw.hints,
        spans: lw.spans,
        cost,
    })
}

fn bind_let(lw: &mut Lowerer, declared: &HashMap<String, &'static str>, name: &Ident, id: Id) {
    check_plain(lw.errors, name);
    let key = name.to_string();
    if let Some(kind) = declared.get(&key) {
        lw.error(
            name.span(),
            format!("`{key}` is already declared as a {kind}; give this `let` another name"),
        );
        return;
    }
    if !matches!(
        lw.graph.node(id),
        crate::graph::Node::Var(_) | crate::graph::Node::Const(_)
    ) {
        lw.hints.entry(id).or_insert_with(|| key.clone());
    }
    lw.scope.insert(key, Binding::Let(id));
}

fn lower_cost(
    lw: &mut Lowerer,
    c: &CostDef,
    base_scope: &HashMap<String, Binding>,
    declared: &HashMap<String, &'static str>,
    states: &[Ident],
    dims: Dims,
) -> CostModel {
    let Dims {
        n,
        declared_states,
        m,
    } = dims;
    let mut target = vec![0.0; n];
    let mut seen = vec![false; n];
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
    let dtau = match &c.dtau {
        None => {
            lw.error(
                c.span,
                "the cost has no `dtau`; add `dtau = 0.1;` (the FLOP horizon Δτ > 0, G = −I/Δτ)",
            );
            1.0
        }
        Some(e) => {
            let v = lw.constant(e, "`dtau`");
            if !(v > 0.0) {
                lw.error_at(&e, format!("`dtau` must be > 0, found {v}"));
            }
            v
        }
    };
    lw.scope = base_scope.clone();
    lw.context = Context::CostLet;
    for (name, value) in &c.lets {
        let id = lw.expr(value);
        bind_let(lw, declared, name, id);
    }
    let zero = lw.graph.constant(0.0);
    lw.context = Context::Penalty;
    let penalty = c.penalty.as_ref().map_or(zero, |e| lw.expr(e));
    lw.context = Context::InputPenalty;
    let input_penalty = c.input_penalty.as_ref().map_or(zero, |e| lw.expr(e));
    CostModel {
        target,
        q,
        s,
        r,
        dtau,
        penalty,
        input_penalty,
        penalty_text: c.penalty.as_ref().map(text_of),
        input_penalty_text: c.input_penalty.as_ref().map(text_of),
    }
}
