//! `flop expand`: the code `plant!` generates, formatted, for the project's models or
//! for any Rust source file (a user's own plants), without nightly: the invocations are
//! found with syn, expanded by the macro's engine (`flop_engine`, the same library the
//! macro runs) and formatted by prettyplease.

use proc_macro2::TokenStream;
use syn::visit::Visit;

/// One plant of a `plant!` invocation found in a source file.
#[derive(Clone, Debug)]
pub struct Invocation {
    /// The plant's name (`?` when the invocation does not parse far enough to tell).
    pub name: String,
    /// The line of the invocation in the file (1-based).
    pub line: usize,
    /// The plant's tokens, after those of its invocation's `shared` block (if any):
    /// an invocation of this plant alone.
    pub tokens: TokenStream,
}

/// Every plant of every `plant!` (or `flop_runtime::plant!`) invocation in `source`,
/// wherever it stands: at the top, in a module, in a function body. `Err` with the
/// line and column when the file is not Rust.
pub fn invocations(source: &str) -> Result<Vec<Invocation>, String> {
    // syn parses nested groups and prefix operators by recursion on this thread's
    // stack: 5,000 nested parentheses overflowed it (issue 37, item 9). The tokens are
    // read without recursion first and held to the macro's own bound.
    let at = |span: proc_macro2::Span| {
        let at = span.start();
        format!("line {}, column {}", at.line, at.column + 1)
    };
    let tokens: TokenStream = source
        .parse()
        .map_err(|e: proc_macro2::LexError| format!("{}: {e}", at(e.span())))?;
    flop_engine::span::check_nesting(&tokens).map_err(|e| format!("{}: {e}", at(e.span())))?;
    let file = syn::parse_file(source).map_err(|e| {
        let at = e.span().start();
        format!("line {}, column {}: {e}", at.line, at.column + 1)
    })?;
    let mut finder = Finder(Vec::new());
    finder.visit_file(&file);
    Ok(finder.0)
}

struct Finder(Vec<Invocation>);

impl<'ast> Visit<'ast> for Finder {
    fn visit_macro(&mut self, mac: &'ast syn::Macro) {
        let is_plant = mac.path.segments.last().is_some_and(|s| s.ident == "plant");
        if is_plant {
            let line = mac
                .path
                .segments
                .first()
                .map_or(0, |s| s.ident.span().start().line);
            for (name, tokens) in flop_engine::split(mac.tokens.clone()) {
                self.0.push(Invocation { name, line, tokens });
            }
        }
        syn::visit::visit_macro(self, mac);
    }
}

/// The generated code of `invocation`, formatted; or, when the invocation has errors,
/// each error with its line and column in the file, as the compiler would report them.
pub fn expand(invocation: &Invocation) -> Result<String, Vec<String>> {
    match flop_engine::analyse(invocation.tokens.clone()) {
        Err((errors, _)) => Err(errors
            .iter()
            .map(|e| {
                let at = e.span().start();
                format!("line {}, column {}: {e}", at.line, at.column + 1)
            })
            .collect()),
        Ok(_) => {
            let out = flop_engine::expand(invocation.tokens.clone());
            let code: syn::File = syn::parse2(out).map_err(|e| vec![e.to_string()])?;
            Ok(prettyplease::unparse(&code))
        }
    }
}

/// The expansion of every plant in `source` named `name` (every plant when `None`),
/// one after the other; `Err` with what went wrong, the names found when none matches.
pub fn expand_source(source: &str, name: Option<&str>) -> Result<String, String> {
    let found = invocations(source)?;
    if found.is_empty() {
        return Err("no `plant! { .. }` invocation in the file".into());
    }
    let picked: Vec<&Invocation> = found
        .iter()
        .filter(|i| name.is_none_or(|n| i.name == n))
        .collect();
    if picked.is_empty() {
        let names: Vec<String> = found.iter().map(|i| format!("`{}`", i.name)).collect();
        return Err(format!(
            "no plant named `{}` in the file; its plants are {}",
            name.unwrap_or_default(),
            names.join(", ")
        ));
    }
    let mut out = String::new();
    for inv in picked {
        match expand(inv) {
            Ok(code) => {
                out.push_str(&format!("// plant `{}` (line {})\n", inv.name, inv.line));
                out.push_str(&code);
            }
            Err(errors) => {
                return Err(format!(
                    "the plant `{}` (line {}) does not expand:\n  {}",
                    inv.name,
                    inv.line,
                    errors.join("\n  ")
                ))
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SOURCE: &str = r#"
        use flop_runtime::plant;
        mod inner {
            flop_runtime::plant! {
                /// One.
                pub First {
                    state { x }
                    input { u }
                    dynamics { der(x) = -x + u; }
                    cost { Q = diag(1.0); R = diag(1.0); dtau = 0.5; }
                }
            }
        }
        fn build() {
            plant! {
                Second {
                    state { y }
                    input { v }
                    dynamics { der(y) = v; }
                    cost { Q = diag(1.0); R = diag(1.0); dtau = 0.5; }
                }
            }
        }
    "#;

    #[test]
    fn plants_are_found_in_modules_and_functions_and_expanded_by_name() {
        let found = invocations(SOURCE).unwrap();
        let names: Vec<&str> = found.iter().map(|i| i.name.as_str()).collect();
        assert_eq!(names, ["First", "Second"]);
        assert_eq!(found[0].line, 4);
        let second = expand_source(SOURCE, Some("Second")).unwrap();
        assert!(second.contains("impl ::flop_runtime::Plant<1, 1> for Second"));
        assert!(!second.contains("for First"));
        let both = expand_source(SOURCE, None).unwrap();
        assert!(both.contains("for First") && both.contains("for Second"));
    }

    #[test]
    fn the_plants_of_one_invocation_expand_by_name_with_their_shared_block() {
        let source = r#"
            plant! {
                shared data { params { k: 2.0 } fn twice(a) = k_of(a) * 2.0; fn k_of(a) = a; }
                pub One { state { x } input { u } dynamics { der(x) = twice(x) + u; }
                          cost { Q = diag(1.0); R = diag(1.0); dtau = 0.5; } }
                pub Two { state { y } input { u } dynamics { der(y) = -k * y + u; }
                          cost { Q = diag(1.0); R = diag(1.0); dtau = 0.5; } }
            }
        "#;
        let names: Vec<String> = invocations(source)
            .unwrap()
            .into_iter()
            .map(|i| i.name)
            .collect();
        assert_eq!(names, ["One", "Two"]);
        let two = expand_source(source, Some("Two")).unwrap();
        assert!(two.contains("for Two") && !two.contains("for One"), "{two}");
        assert!(
            two.contains("mod data {") && two.contains("pub fn twice(a: f64) -> f64"),
            "{two}"
        );
    }

    #[test]
    fn bad_files_say_what_is_wrong_and_where() {
        let e = expand_source(SOURCE, Some("Third")).unwrap_err();
        assert!(e.contains("`First`, `Second`"), "{e}");
        let e = expand_source("fn main() {", None).unwrap_err();
        assert!(e.starts_with("line 1"), "{e}");
        assert!(expand_source("fn main() {}", None)
            .unwrap_err()
            .contains("no `plant!"));
        let broken = "plant! { P { state { x } input { u } dynamics { der(x) = y; } cost { Q = diag(1.0); R = diag(1.0); dtau = 0.5; } } }";
        let e = expand_source(broken, None).unwrap_err();
        assert!(
            e.contains("unknown name `y`") && e.contains("line 1, column 58"),
            "{e}"
        );
    }

    /// 5,000 nested parentheses overflowed the stack in syn (issue 37, item 9); the
    /// bound refuses them with the place, on a thread with a small stack (1 MiB).
    #[test]
    fn deep_nesting_is_refused_at_its_place_without_recursion() {
        let deep = format!(
            "fn main() {{\n    let a = {}1{};\n}}\n",
            "(".repeat(5_000),
            ")".repeat(5_000)
        );
        let e = std::thread::Builder::new()
            .stack_size(1 << 20)
            .spawn(move || expand_source(&deep, None))
            .unwrap()
            .join()
            .expect("no stack overflow")
            .unwrap_err();
        assert!(e.starts_with("line 2, column "), "{e}");
        assert!(e.contains("128"), "{e}");
        // Unbalanced groups are the lexer's error, with their place.
        let e = expand_source("fn f() { (1 ] }", None).unwrap_err();
        assert!(e.starts_with("line 1"), "{e}");
    }
}
