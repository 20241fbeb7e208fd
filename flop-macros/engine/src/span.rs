//! Where things came from: the first and last token of a piece of the user's input,
//! which errors cover, found without walking (or rebuilding) whole expressions.
//!
//! `syn::Error::new_spanned` covers its tokens from the first to the last; keeping
//! only those two spans per node, instead of each subexpression's tokens, keeps
//! lowering linear in the input (a sum of n terms has n prefixes, whose tokens total
//! n²/2) and free of syn's recursive `ToTokens` on deep trees.

use proc_macro2::{Punct, Spacing, Span, TokenStream, TokenTree};
use quote::ToTokens;
use syn::spanned::Spanned;
use syn::Expr;

/// The first and last token's spans of a piece of input.
#[derive(Clone, Copy, Debug)]
pub struct SpanRange {
    /// The first token's span.
    pub first: Span,
    /// The last token's span.
    pub last: Span,
}

impl SpanRange {
    /// One token.
    pub fn single(span: Span) -> Self {
        SpanRange {
            first: span,
            last: span,
        }
    }

    /// From the first token of `self` to the last of `other`.
    pub fn to(self, other: SpanRange) -> Self {
        SpanRange {
            first: self.first,
            last: other.last,
        }
    }

    /// The first and last token of an expression, by walking its left and right edges
    /// (a few steps for anything but a long chain, which the lowering walks once).
    pub fn of(e: &Expr) -> Self {
        SpanRange {
            first: first_span(e),
            last: last_span(e),
        }
    }
}

impl ToTokens for SpanRange {
    /// Two tokens carrying the spans: what `syn::Error::new_spanned` needs to cover
    /// the range.
    fn to_tokens(&self, tokens: &mut TokenStream) {
        for span in [self.first, self.last] {
            let mut p = Punct::new('.', Spacing::Alone);
            p.set_span(span);
            tokens.extend([TokenTree::Punct(p)]);
        }
    }
}

fn first_span(mut e: &Expr) -> Span {
    loop {
        e = match e {
            Expr::Binary(b) => &b.left,
            Expr::MethodCall(m) => &m.receiver,
            Expr::Call(c) => &c.func,
            Expr::Group(g) => &g.expr,
            Expr::Paren(p) => return p.paren_token.span.open(),
            Expr::Lit(l) => return l.lit.span(),
            Expr::Unary(u) => return u.op.span(),
            Expr::If(i) => return i.if_token.span,
            Expr::Block(b) => return b.block.brace_token.span.open(),
            Expr::Array(a) => return a.bracket_token.span.open(),
            Expr::Path(p) => match p.path.segments.first() {
                Some(s) if p.qself.is_none() && p.path.leading_colon.is_none() => {
                    return s.ident.span()
                }
                _ => return e.span(),
            },
            other => return other.span(),
        }
    }
}

fn last_span(mut e: &Expr) -> Span {
    loop {
        e = match e {
            Expr::Binary(b) => &b.right,
            Expr::Unary(u) => &u.expr,
            Expr::Group(g) => &g.expr,
            Expr::If(i) => match &i.else_branch {
                Some((_, otherwise)) => otherwise,
                None => return i.then_branch.brace_token.span.close(),
            },
            Expr::MethodCall(m) => return m.paren_token.span.close(),
            Expr::Call(c) => return c.paren_token.span.close(),
            Expr::Paren(p) => return p.paren_token.span.close(),
            Expr::Lit(l) => return l.lit.span(),
            Expr::Block(b) => return b.block.brace_token.span.close(),
            Expr::Array(a) => return a.bracket_token.span.close(),
            Expr::Path(p) => match p.path.segments.last() {
                Some(s) => return s.ident.span(),
                None => return e.span(),
            },
            other => return other.span(),
        }
    }
}

/// The deepest the input may nest: parentheses, brackets and braces, runs of prefix
/// operators (`- - x`) and chains of `else if`, counted together. syn parses these
/// recursively, on the compiler's stack (8 MiB for the thread that runs proc macros);
/// this bound keeps it, and the engine, far from that (the tests run inputs at the
/// bound on a 1 MiB stack).
pub const MAX_NESTING: usize = 128;

/// One level of the nesting walk: a group's tokens still to read, the depth around
/// it, and the runs at this level so far.
struct Level {
    tokens: proc_macro2::token_stream::IntoIter,
    base: usize,
    /// Prefix operators in a row, reset by an operand.
    prefix: usize,
    /// `else if`s in a row, reset by the end of the expression (`;` or `,`).
    else_ifs: usize,
    after_operand: bool,
    after_else: bool,
}

impl Level {
    fn new(tokens: TokenStream, base: usize) -> Self {
        Level {
            tokens: tokens.into_iter(),
            base,
            prefix: 0,
            else_ifs: 0,
            after_operand: false,
            after_else: false,
        }
    }

    fn depth(&self) -> usize {
        self.base + self.prefix + self.else_ifs
    }
}

/// Checks the nesting of the raw input before syn parses it, without recursion: the
/// error points at the token that goes one level too deep.
pub fn check_nesting(input: &TokenStream) -> syn::Result<()> {
    let mut stack = vec![Level::new(input.clone(), 0)];
    while let Some(level) = stack.last_mut() {
        let mut opened = None;
        while let Some(tt) = level.tokens.next() {
            let span = match &tt {
                TokenTree::Group(g) => {
                    opened = Some((g.stream(), g.span_open()));
                    break;
                }
                TokenTree::Punct(p) if matches!(p.as_char(), '-' | '!') && !level.after_operand => {
                    level.prefix += 1;
                    level.after_else = false;
                    p.span()
                }
                TokenTree::Ident(i) if i == "if" && level.after_else => {
                    level.else_ifs += 1;
                    level.after_else = false;
                    i.span()
                }
                TokenTree::Ident(i) => {
                    level.after_else = i == "else";
                    level.after_operand = !level.after_else && i != "if";
                    if level.after_operand {
                        level.prefix = 0;
                    }
                    continue;
                }
                TokenTree::Literal(_) => {
                    (level.after_operand, level.after_else, level.prefix) = (true, false, 0);
                    continue;
                }
                TokenTree::Punct(p) => {
                    (level.after_operand, level.after_else) = (false, false);
                    if matches!(p.as_char(), ';' | ',') {
                        (level.prefix, level.else_ifs) = (0, 0);
                    }
                    continue;
                }
            };
            if level.depth() > MAX_NESTING {
                return Err(too_deep(span));
            }
        }
        match opened {
            Some((inner, span)) => {
                let depth = level.depth() + 1;
                // The group is an operand of this level.
                (level.after_operand, level.after_else, level.prefix) = (true, false, 0);
                if depth > MAX_NESTING {
                    return Err(too_deep(span));
                }
                stack.push(Level::new(inner, depth));
            }
            None => {
                stack.pop();
            }
        }
    }
    Ok(())
}

fn too_deep(span: Span) -> syn::Error {
    syn::Error::new(
        span,
        format!(
            "this nests more than {MAX_NESTING} levels deep (parentheses, brackets, braces, \
             prefix operators and `else if` chains together); name an inner part with `let`"
        ),
    )
}
