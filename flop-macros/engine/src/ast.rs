//! The model of the macro's input: the `plant!` DSL as parsed tokens.
//!
//! Parsing only checks the shape of the input (sections, separators, that expressions
//! are Rust expressions). Names, sizes and the mathematics are checked later, in
//! [`crate::lower`], which keeps the original tokens of every item here so that each
//! error can point at them.

use proc_macro2::{Span, TokenStream, TokenTree};
use syn::parse::{Parse, ParseStream};
use syn::{braced, parenthesized, Attribute, Expr, Ident, Token, Visibility};

/// A whole `plant!` invocation: one or more plants, and at most one `shared` block of
/// parameters and helper functions that every plant of the invocation gets.
pub struct Invocation {
    /// `shared NAME { params { .. } fn .. }`, if given.
    pub shared: Option<SharedDef>,
    /// The plants, in order.
    pub plants: Vec<PlantDef>,
}

/// `shared NAME { params { .. } fn .. }`: parameters every plant of the invocation
/// declares first, and helper functions every plant may call; emitted as a module
/// `NAME` of plain Rust functions.
pub struct SharedDef {
    /// Its doc comments, for the module.
    pub attrs: Vec<Attribute>,
    /// Visibility of the module.
    pub vis: Visibility,
    /// The module's name.
    pub name: Ident,
    /// The shared parameters.
    pub params: Vec<ParamDef>,
    /// The shared helpers.
    pub helpers: Vec<HelperDef>,
}

/// A helper function, `fn name(a, b) = expr;` or `fn name(a, b) { let .. ; expr }`:
/// inlined wherever it is called. Its result may be a tuple, `(x, y, z)`.
pub struct HelperDef {
    /// Its doc comments.
    pub docs: Vec<Attribute>,
    /// The helper's name.
    pub name: Ident,
    /// Its arguments' names.
    pub args: Vec<Ident>,
    /// The `let`s of a block body, in order.
    pub lets: Vec<LetDef>,
    /// Its result: one expression, or a tuple `(a, b, ..)`.
    pub result: Expr,
}

/// What a `let` binds: one name, or a tuple `(a, b, _)` of names (`None` for `_`).
pub enum Pattern {
    /// `let name = ..;`
    One(Ident),
    /// `let (a, b, _) = ..;`, with the span of the parentheses.
    Tuple(Vec<Option<Ident>>, Span),
}

/// `let pattern = value;`
pub struct LetDef {
    /// What it binds.
    pub pattern: Pattern,
    /// Its value.
    pub value: Expr,
}

/// One term of g(x): `penalty = ..;` (unnamed) or `penalty name = ..;`.
pub struct PenaltyDef {
    /// The term's name, if it has one.
    pub name: Option<Ident>,
    /// Its value.
    pub value: Expr,
    /// Its tokens as written.
    pub tokens: TokenStream,
}

/// One plant of a `plant!` invocation.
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
    /// The states declared `name: disturbance`: constant in the model, estimated by a
    /// filter, and followed by the controller's target (offset-free control).
    pub disturbance_states: Vec<Ident>,
    /// `input { .. }`.
    pub inputs: Option<(Span, Vec<Ident>)>,
    /// Inputs declared `name: actuator(k = ..)` (thesis eq 85-89).
    pub actuators: Vec<ActuatorDef>,
    /// `dynamics { .. }`.
    pub dynamics: Option<(Span, Vec<DynStmt>)>,
    /// `cost { .. }`.
    pub cost: Option<CostDef>,
    /// `output { .. }`: outputs y = c(x) a reference may be given in.
    pub output: Option<OutputDef>,
    /// `fn name(..) = ..;` helpers of this plant.
    pub helpers: Vec<HelperDef>,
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
    /// `let name = value;` or `let (a, b) = value;`
    Let(LetDef),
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

/// The `output { .. }` section: named functions of the states and parameters, y = c(x),
/// such as a tool tip's position, that references may be given in.
pub struct OutputDef {
    /// Span of the `output` keyword.
    pub span: Span,
    /// `let` bindings usable in the outputs.
    pub lets: Vec<LetDef>,
    /// `name = value;`, in order.
    pub outputs: Vec<(Ident, Expr)>,
}

/// The `cost { .. }` block.
pub struct CostDef {
    /// Span of the `cost` keyword.
    pub span: Span,
    /// `let` bindings usable in the penalties.
    pub lets: Vec<LetDef>,
    /// `target { state: value, .. }`; states not named have target 0.
    pub target: Vec<(Ident, Expr)>,
    /// `Q = ..;`
    pub q: Option<MatrixDef>,
    /// `S = ..;`
    pub s: Option<MatrixDef>,
    /// `R = ..;`
    pub r: Option<MatrixDef>,
    /// The terms of g(x): `penalty = ..;` and `penalty name = ..;`, in order.
    pub penalties: Vec<PenaltyDef>,
    /// `input_penalty = ..;`, g(u), and its tokens as written.
    pub input_penalty: Option<(Expr, TokenStream)>,
    /// `dtau = ..;`
    pub dtau: Option<Expr>,
}

const SECTIONS: &str =
    "`params`, `state`, `input`, `dynamics`, `cost`, `output` or a helper `fn name(a, b) = ..;`";
const COST_KEYS: &str =
    "`target`, `Q`, `S`, `R`, `penalty`, `penalty name`, `input_penalty`, `dtau` or `let`";

/// The kinds a state may be marked with, for the messages.
const STATE_KINDS: &str =
    "`angle` (a state compared with its target modulo a full turn, as in `state { theta: angle }`) and `disturbance` (a constant the estimator finds and the controller cancels, as in `state { d: disturbance }`)";

/// The states of a `state { .. }` section: every name, and those marked with a kind.
struct StateList {
    names: Vec<Ident>,
    angles: Vec<Ident>,
    disturbances: Vec<Ident>,
}

/// `state { x, theta: angle, d: disturbance, .. }`.
fn states(
    input: ParseStream,
    docs_out: &mut Vec<(Ident, Vec<Attribute>)>,
) -> syn::Result<StateList> {
    let content;
    braced!(content in input);
    let (mut list, mut angles, mut disturbances) = (Vec::new(), Vec::new(), Vec::new());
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
            if kind == "angle" {
                angles.push(name.clone());
            } else if kind == "disturbance" {
                disturbances.push(name.clone());
            } else {
                return Err(syn::Error::new(
                    kind.span(),
                    format!(
                        "unknown kind `{kind}` for the state `{name}`; the kinds are {STATE_KINDS}"
                    ),
                ));
            }
        }
        list.push(name);
        if content.is_empty() {
            break;
        }
        content.parse::<Token![,]>()?;
    }
    Ok(StateList {
        names: list,
        angles,
        disturbances,
    })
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

/// `params { name: default, .. }`.
fn params(input: ParseStream) -> syn::Result<Vec<ParamDef>> {
    let content;
    braced!(content in input);
    let mut list = Vec::new();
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
        list.push(ParamDef {
            docs,
            name,
            default,
        });
        if content.is_empty() {
            break;
        }
        content.parse::<Token![,]>()?;
    }
    Ok(list)
}

/// `fn name(a, b) = expr;` or `fn name(a, b) { let ..; expr }`, after its doc comments.
fn helper(input: ParseStream, docs: Vec<Attribute>) -> syn::Result<HelperDef> {
    input.parse::<Token![fn]>()?;
    let name: Ident = input.parse().map_err(|e| {
        syn::Error::new(
            e.span(),
            "expected the helper's name, as in `fn magic(s, b) = ..;`",
        )
    })?;
    let args_content;
    parenthesized!(args_content in input);
    let mut args = Vec::new();
    while !args_content.is_empty() {
        let arg: Ident = args_content.parse().map_err(|e| {
            syn::Error::new(
                e.span(),
                "a helper's arguments are plain names, as in `fn magic(s, b, c) = ..;` (every value is an f64)",
            )
        })?;
        args.push(arg);
        if args_content.is_empty() {
            break;
        }
        args_content.parse::<Token![,]>()?;
    }
    if input.peek(Token![->]) {
        return Err(input.error(
            "a helper declares no types (every value is an f64, a tuple result is written `(a, b)`): write `fn name(a, b) = ..;`",
        ));
    }
    if input.peek(Token![=]) {
        input.parse::<Token![=]>()?;
        let result: Expr = input.parse()?;
        input.parse::<Token![;]>()?;
        return Ok(HelperDef {
            docs,
            name,
            args,
            lets: Vec::new(),
            result,
        });
    }
    if !input.peek(syn::token::Brace) {
        return Err(input.error(format!(
            "expected `= expr;` or a block `{{ let ..; expr }}` after `fn {name}(..)`"
        )));
    }
    let content;
    braced!(content in input);
    let mut lets = Vec::new();
    while content.peek(Token![let]) {
        lets.push(let_def(&content)?);
    }
    if content.is_empty() {
        return Err(content.error(format!(
            "the helper `{name}` has no result: end its block with an expression, as in `{{ let a = ..; a * a }}`"
        )));
    }
    let result: Expr = content.parse()?;
    if !content.is_empty() {
        return Err(content.error(
            "a helper's block holds `let`s and then one result expression, with no `;` after it",
        ));
    }
    if input.peek(Token![;]) {
        input.parse::<Token![;]>()?;
    }
    Ok(HelperDef {
        docs,
        name,
        args,
        lets,
        result,
    })
}

/// `let name = value;` or `let (a, b, _) = value;`.
fn let_def(input: ParseStream) -> syn::Result<LetDef> {
    input.parse::<Token![let]>()?;
    let pattern = if input.peek(syn::token::Paren) {
        let content;
        let paren = parenthesized!(content in input);
        let mut names = Vec::new();
        while !content.is_empty() {
            if content.peek(Token![_]) {
                content.parse::<Token![_]>()?;
                names.push(None);
            } else {
                let name = content.parse::<Ident>().map_err(|e| {
                    syn::Error::new(
                        e.span(),
                        "a tuple `let` binds names or `_`, as in `let (fx, fy, _) = rotate(..);`",
                    )
                })?;
                // Rust's own `let (a, a)` is an error too; here the later part won
                // without a word.
                if names.iter().flatten().any(|n: &Ident| *n == name) {
                    return Err(syn::Error::new(
                        name.span(),
                        format!("`{name}` is bound twice in this `let`; give each part its own name, or `_` for a part you do not use"),
                    ));
                }
                names.push(Some(name));
            }
            if content.is_empty() {
                break;
            }
            content.parse::<Token![,]>()?;
        }
        Pattern::Tuple(names, paren.span.join())
    } else {
        Pattern::One(input.parse().map_err(|e| {
            syn::Error::new(e.span(), "expected a name or a tuple of names after `let`, as in `let a = ..;` or `let (a, b) = ..;`")
        })?)
    };
    input.parse::<Token![=]>()?;
    let value: Expr = input.parse()?;
    input.parse::<Token![;]>()?;
    Ok(LetDef { pattern, value })
}

fn duplicate_section(span: Span, what: &str) -> syn::Error {
    syn::Error::new(
        span,
        format!("`{what}` is given twice; merge the two sections into one"),
    )
}

impl Parse for Invocation {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let mut invocation = Invocation {
            shared: None,
            plants: Vec::new(),
        };
        while !input.is_empty() {
            let attrs = input.call(Attribute::parse_outer)?;
            let vis: Visibility = input.parse()?;
            // `shared NAME { .. }`: an identifier `shared`, a name, then the block (a
            // plant named `shared` is followed by its block directly).
            let fork = input.fork();
            let is_shared = fork.parse::<Ident>().is_ok_and(|k| k == "shared")
                && fork.parse::<Ident>().is_ok()
                && fork.peek(syn::token::Brace);
            if is_shared {
                let keyword: Ident = input.parse()?;
                if invocation.shared.is_some() {
                    return Err(syn::Error::new(
                        keyword.span(),
                        "an invocation holds at most one `shared` block; merge the two",
                    ));
                }
                if !invocation.plants.is_empty() {
                    return Err(syn::Error::new(
                        keyword.span(),
                        "the `shared` block comes first, before the plants that use it",
                    ));
                }
                invocation.shared = Some(shared(input, attrs, vis)?);
            } else {
                invocation.plants.push(plant(input, attrs, vis)?);
            }
        }
        if invocation.plants.is_empty() {
            let message = if invocation.shared.is_some() {
                "a `shared` block is shared by the plants after it, and none follows; add a plant, as in `pub Car { .. }`"
            } else {
                "expected a plant, as in `plant! { pub CartPole { .. } }`"
            };
            return Err(syn::Error::new(Span::call_site(), message));
        }
        Ok(invocation)
    }
}

/// What [`check_item_names`] found: an error per clash, at the later name, and what
/// the expansion leaves out so that the rest still expands (the user then sees the
/// clash, not a dozen errors about conflicting definitions).
#[derive(Default)]
pub struct NameClashes {
    /// One error per clash.
    pub errors: Vec<syn::Error>,
    /// The plants left out (by index), each named as an item before it.
    pub dropped_plants: Vec<usize>,
    /// Whether the `shared` block's module is left out (its parameters and helpers
    /// still reach the plants).
    pub drop_shared: bool,
}

/// The items an invocation defines must have distinct names: two plants of one name,
/// or a `shared` block named as a plant or as one of a plant's generated items
/// (`AParams`, `AStates`, `AInputs`, `a_equations`), gave a dozen rustc errors about
/// conflicting definitions inside the expansion (issue 37, item 9). Each error points
/// at the later name and says which item holds it first.
pub fn check_item_names(invocation: &Invocation) -> NameClashes {
    let mut clashes = NameClashes::default();
    // (name, what defines it) for every kept plant's items so far, in order; the
    // shared block's name is checked against them all at the end, at its own token.
    let mut taken: Vec<(String, String)> = Vec::new();
    for (index, plant) in invocation.plants.iter().enumerate() {
        let generated = crate::names::generated_items(&plant.name);
        let clash = generated.iter().find_map(|(name, what)| {
            taken
                .iter()
                .find(|(taken, _)| taken == name)
                .map(|(_, first)| (name, what, first))
        });
        if let Some((name, what, first)) = clash {
            let message = if plant.name == name {
                format!(
                    "`{name}` is already the name of {first} in this `plant!`; give each plant a name of its own"
                )
            } else {
                format!(
                    "`{name}` is {what} that `plant!` generates for `{}`, and {first} is named `{name}` already; rename one of them",
                    plant.name
                )
            };
            clashes
                .errors
                .push(syn::Error::new(plant.name.span(), message));
            clashes.dropped_plants.push(index);
            continue;
        }
        for (name, what) in generated {
            let holder = if plant.name == name {
                format!("the plant `{name}`")
            } else {
                format!("{what} of the plant `{}`", plant.name)
            };
            taken.push((name, holder));
        }
    }
    // A shared block named as a plant's item: point at the shared name.
    if let Some(shared) = &invocation.shared {
        let name = shared.name.to_string();
        if let Some((_, holder)) = taken.iter().find(|(n, _)| *n == name) {
            clashes.errors.push(syn::Error::new(
                shared.name.span(),
                format!(
                    "the `shared` block becomes a module `{name}`, and `{name}` is already {holder}; name the block otherwise, as in `shared {}_shared {{ .. }}`",
                    crate::names::snake_case(&name)
                ),
            ));
            clashes.drop_shared = true;
        }
    }
    clashes
}

/// `shared NAME { params { .. } fn .. }`, after its attributes and visibility.
fn shared(input: ParseStream, attrs: Vec<Attribute>, vis: Visibility) -> syn::Result<SharedDef> {
    let name: Ident = input.parse()?;
    let body;
    braced!(body in input);
    let mut def = SharedDef {
        attrs,
        vis,
        name,
        params: Vec::new(),
        helpers: Vec::new(),
    };
    let mut seen_params = false;
    while !body.is_empty() {
        let docs = doc_comments(&body)?;
        if body.peek(Token![fn]) {
            def.helpers.push(helper(&body, docs)?);
            continue;
        }
        let key: Ident = body.parse().map_err(|e| {
            syn::Error::new(
                e.span(),
                "a `shared` block holds `params { .. }` and helpers `fn name(a, b) = ..;`",
            )
        })?;
        if key != "params" {
            return Err(syn::Error::new(
                key.span(),
                format!("`{key}` cannot be shared: a `shared` block holds `params {{ .. }}` and helpers `fn name(a, b) = ..;`; states, inputs, dynamics and costs belong to each plant"),
            ));
        }
        if seen_params {
            return Err(duplicate_section(key.span(), "params"));
        }
        seen_params = true;
        def.params = params(&body)?;
    }
    Ok(def)
}

impl Parse for PlantDef {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        let attrs = input.call(Attribute::parse_outer)?;
        let vis: Visibility = input.parse()?;
        plant(input, attrs, vis)
    }
}

/// One plant, after its attributes and visibility.
fn plant(input: ParseStream, attrs: Vec<Attribute>, vis: Visibility) -> syn::Result<PlantDef> {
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
        disturbance_states: Vec::new(),
        inputs: None,
        actuators: Vec::new(),
        dynamics: None,
        cost: None,
        output: None,
        helpers: Vec::new(),
    };
    let mut seen_params = false;
    while !body.is_empty() {
        // A doc comment before a section documents nothing generated: accepted.
        let docs = doc_comments(&body)?;
        if body.peek(Token![fn]) {
            def.helpers.push(helper(&body, docs)?);
            continue;
        }
        let key: Ident = body
            .parse()
            .map_err(|e| syn::Error::new(e.span(), format!("expected a section: {SECTIONS}")))?;
        let span = key.span();
        match key.to_string().as_str() {
            "params" => {
                if seen_params {
                    return Err(duplicate_section(span, "params"));
                }
                seen_params = true;
                def.params = params(&body)?;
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
                let list = states(&body, &mut def.name_docs)?;
                if def.states.is_some() {
                    return Err(duplicate_section(span, "state"));
                }
                def.states = Some((span, list.names));
                def.angle_states = list.angles;
                def.disturbance_states = list.disturbances;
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
            "output" => {
                if def.output.is_some() {
                    return Err(duplicate_section(span, "output"));
                }
                def.output = Some(parse_output(span, &body)?);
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

impl Parse for DynStmt {
    fn parse(input: ParseStream) -> syn::Result<Self> {
        // A `let`'s or an equation's doc comment documents no generated item.
        doc_comments(input)?;
        if input.peek(Token![let]) {
            return Ok(DynStmt::Let(let_def(input)?));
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

/// `output { let a = ..; tip_x = ..; tip_y = ..; }`.
fn parse_output(span: Span, input: ParseStream) -> syn::Result<OutputDef> {
    let content;
    braced!(content in input);
    let mut output = OutputDef {
        span,
        lets: Vec::new(),
        outputs: Vec::new(),
    };
    while !content.is_empty() {
        doc_comments(&content)?;
        if content.peek(Token![let]) {
            output.lets.push(let_def(&content)?);
            continue;
        }
        let name: Ident = content.parse().map_err(|e| {
            syn::Error::new(
                e.span(),
                "expected `let name = ..;` or an output, as in `tip_x = l * q.cos();`",
            )
        })?;
        content.parse::<Token![=]>().map_err(|e| {
            syn::Error::new(
                e.span(),
                format!("expected `=` after the output `{name}`, as in `{name} = l * q.cos();`"),
            )
        })?;
        let value: Expr = content.parse()?;
        content.parse::<Token![;]>()?;
        output.outputs.push((name, value));
    }
    Ok(output)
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
        penalties: Vec::new(),
        input_penalty: None,
        dtau: None,
    };
    let mut seen_target = false;
    while !content.is_empty() {
        doc_comments(&content)?;
        if content.peek(Token![let]) {
            cost.lets.push(let_def(&content)?);
            continue;
        }
        let key: Ident = content
            .parse()
            .map_err(|e| syn::Error::new(e.span(), format!("expected {COST_KEYS}")))?;
        let twice = || syn::Error::new(key.span(), format!("`{key}` is given twice in `cost`"));
        if key == "penalty" && content.peek(Ident) {
            // `penalty name = ..;`: a named term of g(x).
            let name: Ident = content.parse()?;
            content.parse::<Token![=]>().map_err(|e| {
                syn::Error::new(
                    e.span(),
                    format!("expected `=` after `penalty {name}`, as in `penalty {name} = ..;`"),
                )
            })?;
            let (value, tokens) = expr_with_tokens(&content)?;
            content.parse::<Token![;]>()?;
            cost.penalties.push(PenaltyDef {
                name: Some(name),
                value,
                tokens,
            });
            continue;
        }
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
            "penalty" => {
                if cost.penalties.iter().any(|p| p.name.is_none()) {
                    return Err(syn::Error::new(
                        key.span(),
                        "`penalty` is given twice in `cost`; add the terms in one `penalty = ..;`, or name each, as in `penalty obstacle = ..;`",
                    ));
                }
                cost.penalties.push(PenaltyDef {
                    name: None,
                    value,
                    tokens,
                });
            }
            "input_penalty" => {
                if cost.input_penalty.is_some() {
                    return Err(twice());
                }
                cost.input_penalty = Some((value, tokens));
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
