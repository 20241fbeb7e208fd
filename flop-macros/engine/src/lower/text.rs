//! The source text of expressions, for the doc comments of the generated code.

use proc_macro2::TokenStream;

/// The source text of an expression on one line, spaced as a person would write it
/// (for the doc comments of the generated code).
pub(super) fn text_of(tokens: &TokenStream) -> String {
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
    walk(tokens.clone(), &mut out);
    out.split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .replace("( ", "(")
        .replace(" )", ")")
        .replace(" ,", ",")
        .replace(",", ", ")
        .replace(",  ", ", ")
}
