//! The model of the macro's input: the `plant!` DSL as parsed tokens.
//!
//! Parsing only checks the shape of the input (sections, separators, that expressions
//! are Rust expressions). Names, sizes and the mathematics are checked later, in
//! [`crate::lower`], which keeps the original tokens of every item here so that each
//! error can point at them.

use proc_macro2::{Span, TokenStream, TokenTree};
use syn::parse::{Parse, ParseStream};
use syn::{braced, parenthesized, Attribute, Expr, Ident, Token, Visibility};

/// A whole `plant!` invocation: one plant.
pub struct PlantDef {
    /// Outer attributes, doc comments among them; copied onto the generated struct.
    pub attrs: Vec<Attribute>,
    /// Visibility of the generated items.
    pub vis: Visibility,
    /// The plant's type name.
    pub name: Ident,
    /// `params { name: default, .. }`.
    pub params: Vec<ParamDef>,
    /// `state { .. }`, with the span of the section keyword.
    pub states: Option<(Span, Vec<Ident>)>,
    /// The doc comments of the states and inputs, by name, for the plant's docs.
    pub name_docs: Vec<(Ident, Vec<Attribute>)>,
    /// The states declared `name: angle`: compared with their target modulo a turn.
    pub angle_states: Vec<Ident>,
    /// `input { .. }`.
    pub inputs: Option<(Span, Vec<Ident>)>,
    /// Inputs declared `name: actuator(k = ..)` (thesis eq 85-89).
    pub actuators: Vec<ActuatorDef>,
    /// `dynamics { .. }`.
    pub dynamics: Option<(Span, Vec<DynStmt>)>,
    /// `cost { .. }`.
    pub cost: Option<CostDef>,
    /// Span of the plant's name, where errors about the whole plant point.
    pub span: Span,
}

/// One parameter and its default value.
pub struct ParamDef {
    /// Its doc comments, for its field of the parameter struct.
    pub docs: Vec<Attribute>,
    /// The parameter's name.
    pub name: Ident,
    /// Its default, a constant expression.
    pub default: Expr,
}

/// An input declared as a first-order actuator, `thrust: actuator(k = 10.0)`: the
/// input becomes a state driven by a new input `thrust_cmd`,
/// der(thrust) = thrust_k · (thrust_cmd − thrust) (thrust_k a parameter, default k).
pub struct ActuatorDef {
    /// The input's name, which becomes the actuator state.
    pub input: Ident,
    /// The rate k > 0 [1/s].
    pub k: Expr,
}

/// A statement of the `dynamics` block.
pub enum DynStmt {
    /// `let name = value;`
    Let {
        /// The bound name.
        name: Ident,
        /// Its value.
        value: Expr,
    },
    /// `der(state) = value;`
    Der {
        /// The state whose derivative this defines.
        state: Ident,
        /// Its value.
        value: Expr,
        /// The value's tokens as written (for the docs; no walk of `value` needed).
        tokens: TokenStream,
    },
}

/// A matrix weight: `diag(a, b, ..)` or `[[a, b], [c, d]]`, kept as the user's
/// expression and interpreted in [`crate::lower`].
pub struct MatrixDef {
    /// The key's name (`Q`, `S` or `R`).
    pub key: Ident,
    /// The matrix expression.
    pub value: Expr,
}

/// The `cost { .. }` block.
pub struct CostDef {
    /// Span of the `cost` keyword.
    pub span: Span,
    /// `let` bindings usable in the penalties.
    pub lets: Vec<(Ident, Expr)>,
    /// `target { state: value, .. }`; states not named have target 0.
    pub target: Vec<(Ident, Expr)>,
    /// `Q = ..;`
    pub q: Option<MatrixDef>,
    /// `S = ..;`
    pub s: Option<MatrixDef>,
    /// `R = ..;`
    pub r: Option<MatrixDef>,
    /// `penalty = ..;`, g(x), and its tokens as written.
    pub penalty: Option<(Expr, TokenStream)>,
    /// `input_penalty = ..;`, g(u), and its tokens as written.
    pub input_penalty: Option<(Expr, TokenStream)>,
    /// `dtau = ..;`
    pub dtau: Option<Expr>,
}

const SECTIONS: &str = "`params`, `state`, `input`, `dynamics` or `cost`";
const COST_KEYS: &str = "`target`, `Q`, `S`, `R`, `penalty`, `input_penalty`, `dtau` or `let`";

/// The kinds a state may be marked with, for the messages.
const STATE_KINDS: &str =
    "`angle` (a state compared with its target modulo a full turn, as in `state { theta: angle }`)";

/// `state { x, theta: angle, .. }`: the names, and those marked `angle`.
fn states(
    input: ParseStream,
    docs_out: &mut Vec<(Ident, Vec<Attribute>)>,
) -> syn::Result<(Vec<Ident>, Vec<Ident>)> {
    let content;
    braced!(content in input);
    let (mut list, mut angles) = (Vec::new(), Vec::new());
    while !content.is_empty() {
        let docs = doc_comments(&content)?;
        let name: Ident = content.parse()?;
        if !docs.is_empty() {
            docs_out.push((name.clone(), docs));
        }
        if content.peek(Token![:]) {
            content.parse::<Token![:]>()?;
            let kind: Ident = content.parse().map_err(|e| {
                syn::Error::new(
                    e.span(),
                    format!("expected the state's kind: {STATE_KINDS}"),
                )
            })?;
            if kind != "angle" {
                return Err(syn::Error::new(
                    kind.span(),
                    format!(
                        "unknown kind `{kind}` for the state `{name}`; the kinds are {STATE_KINDS}"
                    ),
                ));
            }
            angles.push(name.clone());
        }
        list.push(name);
        if content.is_empty() {
            break;
        }
        content.parse::<Token![,]>()?;
    }
    Ok((list, angles))
}

/// `input { a, b: actuator(k = 10.0), .. }`.
fn inputs(
    input: ParseStream,
    docs_out: &mut Vec<(Ident, Vec<Attribute>)>,
) -> syn::Result<(Vec<Ident>, Vec<ActuatorDef>)> {
    let content;
    braced!(content in input);
    let (mut list, mut actuators) = (Vec::new(), Vec::new());
    while !content.is_empty() {
        let docs = doc_comments(&content)?;
        let name: Ident = content.parse()?;
        if !docs.is_empty() {
            docs_out.push((name.clone(), docs));
        }
        if content.peek(Token![:]) {
            content.parse::<Token![:]>()?;
            let kind: Ident = content.parse()?;
            if kind == "angle" {
                return Err(syn::Error::new(
                    kind.span(),
                    format!("`angle` marks a state, compared with its target modulo a full turn; an input has no target to wrap: write `{name}`, or `{name}: actuator(k = 10.0)`, or declare an angle in `state {{ .. }}`"),
                ));
            }
            if kind != "actuator" {
                return Err(syn::Error::new(
                    kind.span(),
                    format!("expected `actuator(k = ..)`, as in `{name}: actuator(k = 10.0)`"),
                ));
            }
            let args;
            parenthesized!(args in content);
            let key: Ident = args.parse()?;
            if key != "k" {
                return Err(syn::Error::new(
                    key.span(),
                    "an actuator takes its rate: `actuator(k = 10.0)`",
                ));
            }
            args.parse::<Token![=]>()?;
            let k: Expr = args.parse()?;
            if !args.is_empty() {
                return Err(args.error("an actuator takes one argument, `k = ..`"));
            }
            actuators.push(ActuatorDef {
                input: name.clone(),
                k,
            });
        }
        list.push(name);
        if content.is_empty() {
            break;
        }
        content.parse::<Token![,]>()?;
    }
    Ok((list, actuators))
}

fn duplicate_section(span: Span, what: &str) -> syn::Error {
    syn::Error::new(
        span,
        format!("`{what}` is given twice; merge the two sections into one"),
    )
}

impl Parse for PlantDef {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let attrs = input.call(Attribute::parse_outer)?;
        let vis: Visibility = input.parse()?;
        let name: Ident = input.parse().map_err(|e| {
            syn::Error::new(
                e.span(),
                "expected the plant's name, as in `plant! { pub CartPole { .. } }`",
            )
        })?;
        let body;
        braced!(body in input);
        let mut def = PlantDef {
            attrs,
            vis,
            span: name.span(),
            name,
            params: Vec::new(),
            states: None,
            name_docs: Vec::new(),
            angle_states: Vec::new(),
            inputs: None,
            actuators: Vec::new(),
            dynamics: None,
            cost: None,
        };
        let mut seen_params = false;
        while !body.is_empty() {
            // A doc comment before a section documents nothing generated: accepted.
            doc_comments(&body)?;
            let key: Ident = body.parse().map_err(|e| {
                syn::Error::new(e.span(), format!("expected a section: {SECTIONS}"))
            })?;
            let span = key.span();
            match key.to_string().as_str() {
                "params" => {
                    if seen_params {
                        return Err(duplicate_section(span, "params"));
                    }
                    seen_params = true;
                    let content;
                    braced!(content in body);
                    while !content.is_empty() {
                        let docs = doc_comments(&content)?;
                        let name: Ident = content.parse()?;
                        content.parse::<Token![:]>().map_err(|e| {
                            syn::Error::new(
                                e.span(),
                                format!("expected `:` and a default value, as in `{name}: 1.0`"),
                            )
                        })?;
                        let default: Expr = content.parse()?;
                        if matches!(&default, Expr::Path(p) if p.path.is_ident("angle")) {
                            return Err(syn::Error::new_spanned(
                                &default,
                                format!("`angle` marks a state, compared with its target modulo a full turn; a parameter takes a default value, as in `{name}: 1.0`, and an angle is declared in `state {{ {name}: angle }}`"),
                            ));
                        }
                        def.params.push(ParamDef {
                            docs,
                            name,
                            default,
                        });
                        if content.is_empty() {
                            break;
                        }
                        content.parse::<Token![,]>()?;
                    }
                }
                "input" => {
                    if def.inputs.is_some() {
                        return Err(duplicate_section(span, "input"));
                    }
                    let (list, actuators) = inputs(&body, &mut def.name_docs)?;
                    def.inputs = Some((span, list));
                    def.actuators = actuators;
                }
                "state" => {
                    let (list, angles) = states(&body, &mut def.name_docs)?;
                    if def.states.is_some() {
                        return Err(duplicate_section(span, "state"));
                    }
                    def.states = Some((span, list));
                    def.angle_states = angles;
                }
                "dynamics" => {
                    if def.dynamics.is_some() {
                        return Err(duplicate_section(span, "dynamics"));
                    }
                    let content;
                    braced!(content in body);
                    let mut stmts = Vec::new();
                    while !content.is_empty() {
                        stmts.push(content.parse()?);
                    }
                    def.dynamics = Some((span, stmts));
                }
                "cost" => {
                    if def.cost.is_some() {
                        return Err(duplicate_section(span, "cost"));
                    }
                    def.cost = Some(parse_cost(span, &body)?);
                }
                other => {
                    return Err(syn::Error::new(
                        span,
                        format!("unknown section `{other}`; expected {SECTIONS}"),
                    ))
                }
            }
        }
        Ok(def)
    }
}

impl Parse for DynStmt {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        // A `let`'s or an equation's doc comment documents no generated item.
        doc_comments(input)?;
        if input.peek(Token![let]) {
            input.parse::<Token![let]>()?;
            let name: Ident = input.parse()?;
            input.parse::<Token![=]>()?;
            let value: Expr = input.parse()?;
            input.parse::<Token![;]>()?;
            return Ok(DynStmt::Let { name, value });
        }
        let key: Ident = input.parse().map_err(|e| {
            syn::Error::new(e.span(), "expected `let name = ..;` or `der(state) = ..;`")
        })?;
        if key != "der" {
            return Err(syn::Error::new(
                key.span(),
                format!("expected `let {key} = ..;` or `der(state) = ..;`"),
            ));
        }
        let content;
        parenthesized!(content in input);
        let state: Ident = content.parse()?;
        if !content.is_empty() {
            return Err(content.error("`der(..)` takes one state name"));
        }
        input.parse::<Token![=]>()?;
        let (value, tokens) = expr_with_tokens(input)?;
        input.parse::<Token![;]>()?;
        Ok(DynStmt::Der {
            state,
            value,
            tokens,
        })
    }
}

fn parse_cost(span: Span, input: ParseStream) -> syn::Result<CostDef> {
    let content;
    braced!(content in input);
    let mut cost = CostDef {
        span,
        lets: Vec::new(),
        target: Vec::new(),
        q: None,
        s: None,
        r: None,
        penalty: None,
        input_penalty: None,
        dtau: None,
    };
    let mut seen_target = false;
    while !content.is_empty() {
        doc_comments(&content)?;
        if content.peek(Token![let]) {
            content.parse::<Token![let]>()?;
            let name: Ident = content.parse()?;
            content.parse::<Token![=]>()?;
            let value: Expr = content.parse()?;
            content.parse::<Token![;]>()?;
            cost.lets.push((name, value));
            continue;
        }
        let key: Ident = content
            .parse()
            .map_err(|e| syn::Error::new(e.span(), format!("expected {COST_KEYS}")))?;
        let twice = || syn::Error::new(key.span(), format!("`{key}` is given twice in `cost`"));
        if key == "target" {
            if seen_target {
                return Err(twice());
            }
            seen_target = true;
            let inner;
            braced!(inner in content);
            while !inner.is_empty() {
                doc_comments(&inner)?;
                let name: Ident = inner.parse()?;
                inner.parse::<Token![:]>()?;
                let value: Expr = inner.parse()?;
                cost.target.push((name, value));
                if inner.is_empty() {
                    break;
                }
                inner.parse::<Token![,]>()?;
            }
            if content.peek(Token![;]) {
                content.parse::<Token![;]>()?;
            }
            continue;
        }
        content.parse::<Token![=]>().map_err(|e| {
            syn::Error::new(
                e.span(),
                format!("expected `=` after `{key}`, as in `{key} = ..;`"),
            )
        })?;
        let (value, tokens) = expr_with_tokens(&content)?;
        content.parse::<Token![;]>()?;
        let matrix = |key: &Ident, value: Expr| MatrixDef {
            key: key.clone(),
            value,
        };
        let name = key.to_string();
        match name.as_str() {
            "Q" | "S" | "R" => {
                let slot = match name.as_str() {
                    "Q" => &mut cost.q,
                    "S" => &mut cost.s,
                    _ => &mut cost.r,
                };
                if slot.is_some() {
                    return Err(twice());
                }
                *slot = Some(matrix(&key, value));
            }
            "penalty" | "input_penalty" => {
                let slot = if name == "penalty" {
                    &mut cost.penalty
                } else {
                    &mut cost.input_penalty
                };
                if slot.is_some() {
                    return Err(twice());
                }
                *slot = Some((value, tokens));
            }
            "dtau" => {
                if cost.dtau.is_some() {
                    return Err(twice());
                }
                cost.dtau = Some(value);
            }
            _ => {
                return Err(syn::Error::new(
                    key.span(),
                    format!("unknown cost entry `{key}`; expected {COST_KEYS}"),
                ))
            }
        }
    }
    Ok(cost)
}

/// The doc comments (`/// ..`) before an item of a block; any other attribute is an
/// error.
fn doc_comments(input: ParseStream) -> syn::Result<Vec<Attribute>> {
    let attrs = input.call(Attribute::parse_outer)?;
    for a in &attrs {
        if !a.path().is_ident("doc") {
            return Err(syn::Error::new_spanned(
                a,
                "only doc comments (`/// ..`) may precede an item here",
            ));
        }
    }
    Ok(attrs)
}

/// An expression and the tokens it was parsed from, read once: the tokens serve the
/// docs, without a walk of the (possibly deep) tree.
fn expr_with_tokens(input: ParseStream) -> syn::Result<(Expr, TokenStream)> {
    let fork = input.fork();
    let value: Expr = input.parse()?;
    let mut tokens = TokenStream::new();
    while fork.cursor() != input.cursor() && !fork.is_empty() {
        let tt: TokenTree = fork.parse()?;
        tokens.extend([tt]);
    }
    Ok((value, tokens))
}
