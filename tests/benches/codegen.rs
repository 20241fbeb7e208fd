//! The generated code's size and the macro's cost, per model (`rigid13` is the 13-state
//! rigid body of `tests/tests/common/rigid_body.rs`, the MRI robot's structure) and for a
//! synthetic family of growing plants (`chain`), and one equation of growing length (`sum`,
//! to 5,000 terms): lines of formatted code, arithmetic operations of φ alone
//! and of the fused evaluation (φ, Φ, h, γ) with the engine's sharing and as trees with
//! none, and the median time of one expansion.
//!
//! `cargo bench -p tests --bench codegen` (a few seconds; docs/performance.md).

use std::time::Instant;

use proc_macro2::TokenStream;

#[path = "codegen_sources.rs"]
mod sources;

fn report(name: &str, tokens: TokenStream) {
    let mut analysis = match flop_engine::analyse(tokens.clone()) {
        Ok(a) => a,
        Err((errors, _)) => panic!("{name}: {}", errors[0]),
    };
    // The fused body as emitted: with its repeated divisors' reciprocals shared.
    let fused = analysis.plan().fused.roots;
    let (model, d) = (&analysis.model, &analysis.derived);
    let g = &model.graph;
    let code: syn::File = syn::parse2(flop_engine::expand(tokens.clone())).expect("valid Rust");
    let lines = prettyplease::unparse(&code).lines().count();
    // 21 expansions, or as many as fit in 5 s (at least 3) for the largest plants.
    let mut times: Vec<f64> = Vec::new();
    let budget = Instant::now();
    while times.len() < 21 && (times.len() < 3 || budget.elapsed().as_secs_f64() < 5.0) {
        let start = Instant::now();
        std::hint::black_box(flop_engine::expand(tokens.clone()));
        times.push(start.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{name:<12} {:>3} {:>3} {lines:>6} {:>8} {:>10} {:>12} {:>8.2}",
        model.states.len(),
        model.inputs.len(),
        g.op_count(&d.phi),
        g.op_count(&fused),
        g.tree_op_count(&fused),
        times[times.len() / 2]
    );
}

fn main() {
    println!(
        "{:<12} {:>3} {:>3} {:>6} {:>8} {:>10} {:>12} {:>8}",
        "model", "n", "m", "lines", "ops φ", "ops fused", "fused, tree", "ms/exp"
    );
    for plant in sources::plants() {
        report(&plant.label, plant.tokens);
    }
}
