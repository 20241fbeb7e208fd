//! The `output` section: named outputs y = c(x) of the states and parameters (a tool
//! tip's position), that references may be given in. Each is checked to read no input
//! (`scope.rs`), named once, and named apart from what the plant declares.

use syn::Ident;

use super::scope::{Context, Declared};
use super::Lowerer;
use crate::ast::OutputDef;
use crate::graph::{Id, Node};

/// The most outputs one plant may declare (as for states and inputs).
const MAX_OUTPUTS: usize = super::MAX_VARS;

/// Lowers `output { .. }`: its `let`s, then each output in order.
pub(super) fn lower_outputs(
    lw: &mut Lowerer,
    def: &OutputDef,
    declared: &Declared,
) -> Vec<(Ident, Id)> {
    lw.scope = declared.base.clone();
    lw.context = Context::Output;
    for l in &def.lets {
        lw.lower_let(l, Some(declared));
    }
    if def.outputs.is_empty() {
        lw.error(
            def.span,
            "the `output` section declares no output; add one, as in `output { tip_x = l * q.cos(); }`, or remove the section",
        );
    }
    if def.outputs.len() > MAX_OUTPUTS {
        lw.error(
            def.span,
            format!("a plant declares at most {MAX_OUTPUTS} outputs"),
        );
    }
    let mut outputs: Vec<(Ident, Id)> = Vec::new();
    for (name, value) in def.outputs.iter().take(MAX_OUTPUTS) {
        if outputs.iter().any(|(n, _)| n == name) {
            lw.error(
                name.span(),
                format!("the output `{name}` is declared twice; give each output its own name"),
            );
        }
        let id = lw.expr(value);
        if !matches!(lw.graph.node(id), Node::Var(_) | Node::Const(_)) {
            lw.hints.entry(id).or_insert_with(|| name.to_string());
        }
        outputs.push((name.clone(), id));
    }
    outputs
}
