//! What a plant costs to compile, in a crate that holds it and nothing else.
//!
//! For each plant (the models', the 13-state rigid body of `tests/tests/common/rigid_body.rs`,
//! the synthetic chains of `codegen.rs` and its sums of up to 5,000 terms) this writes a
//! probe crate under `target/compile-probe/`: the plant, and a `main` that runs its controller and one
//! simulation, so that the generated code is monomorphised into the controller and the
//! simulator as in a user's program. It builds each probe once (the dependencies are
//! shared and built once), then times three rebuilds of the probe crate alone after
//! touching its source, in debug and in release, without incremental compilation, and
//! prints the medians.
//!
//! `cargo bench -p tests --bench compile_cost` (a few minutes; offline, from the
//! workspace's lock file); `FLOP_PROBES=sum` measures the plants whose label starts so,
//! and `FLOP_PROBE_RUNTIME=path/to/flop-runtime` builds against another checkout.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

#[path = "codegen_sources.rs"]
mod sources;

/// The probe crate's source for one plant: `tokens` is the `plant!` body and `name`
/// the plant's type.
fn probe_main(name: &str, tokens: &str, n: usize, m: usize) -> String {
    format!(
        r#"use flop_runtime::{{plant, simulate, CostSpec, FlopController, InputLinearisation, Plant, SimConfig, SVector}};

plant! {{ {tokens} }}

fn main() {{
    let plant = {name}::default();
    let cost: CostSpec<{n}, {m}> = {name}::default_cost();
    let x0 = cost.target + SVector::<f64, {n}>::repeat(0.01);
    let mut sum = 0.0;
    if let Ok(mut c) = FlopController::new(plant, cost) {{
        sum += c.control(&x0).map_or(0.0, |u| u.sum());
        if let Ok(t) = simulate(&plant, &mut c, x0, &cost, &SVector::zeros(), &SimConfig::new(0.1, 1e-3)) {{
            sum += t.final_cost();
        }}
    }}
    if let Ok(mut c) = FlopController::with_linearisation(plant, cost, InputLinearisation::EveryStep) {{
        sum += c.control(&x0).map_or(0.0, |u| u.sum());
    }}
    println!("{{sum}}");
}}
"#
    )
}

fn write_probe(root: &Path, runtime: &Path, crate_name: &str, main: &str) -> PathBuf {
    let dir = root.join(crate_name);
    std::fs::create_dir_all(dir.join("src")).expect("probe directory");
    let manifest = format!(
        "[package]\nname = \"{crate_name}\"\nversion = \"0.0.0\"\nedition = \"2021\"\npublish = false\n\n\
         [dependencies]\nflop-runtime = {{ path = {runtime:?} }}\n\n\
         # Its own workspace, outside flop's.\n[workspace]\n\n\
         [profile.dev]\nopt-level = 1\n\n[profile.dev.package.\"*\"]\nopt-level = 2\n"
    );
    std::fs::write(dir.join("Cargo.toml"), manifest).expect("probe manifest");
    std::fs::write(dir.join("src/main.rs"), main).expect("probe source");
    dir
}

/// Seconds of `cargo build` in `dir` (`release` or not), or an error message.
fn build(dir: &Path, target: &Path, release: bool) -> Result<f64, String> {
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    // Without incremental compilation: a rebuild then compiles the whole probe crate,
    // which is the plant's cost, where incremental reuse would time only the edit.
    cmd.current_dir(dir)
        .env("CARGO_TARGET_DIR", target)
        .env("CARGO_INCREMENTAL", "0")
        .args(["build", "--offline", "--quiet"]);
    if release {
        cmd.arg("--release");
    }
    let start = Instant::now();
    let out = cmd.output().map_err(|e| e.to_string())?;
    if !out.status.success() {
        return Err(String::from_utf8_lossy(&out.stderr).into_owned());
    }
    Ok(start.elapsed().as_secs_f64())
}

/// The median of three rebuilds after touching the source.
fn rebuild(dir: &Path, target: &Path, release: bool) -> Result<f64, String> {
    build(dir, target, release)?; // the first build, or nothing to do
    let main = dir.join("src/main.rs");
    let text = std::fs::read_to_string(&main).map_err(|e| e.to_string())?;
    let mut times = Vec::new();
    for k in 0..3 {
        // A changed comment: the crate is rebuilt, the dependencies are not.
        std::fs::write(&main, format!("{text}// rebuild {k}\n")).map_err(|e| e.to_string())?;
        times.push(build(dir, target, release)?);
    }
    std::fs::write(&main, text).map_err(|e| e.to_string())?;
    times.sort_by(f64::total_cmp);
    Ok(times[1])
}

/// The lines of a failed build's output that say why (rustc's own crash report is long).
fn summary(stderr: &str) -> String {
    let why: Vec<&str> = stderr
        .lines()
        .filter(|l| l.contains("error") || l.contains("overflow") || l.contains("SIGSEGV"))
        .take(4)
        .collect();
    if why.is_empty() {
        stderr.lines().take(4).collect::<Vec<_>>().join(" | ")
    } else {
        why.join(" | ")
    }
}

fn main() {
    let workspace = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let workspace = workspace.canonicalize().expect("workspace root");
    // `FLOP_PROBE_RUNTIME=/elsewhere/flop-runtime` builds the probes against another
    // checkout's runtime and macro (a before/after comparison of the engine).
    let runtime = std::env::var_os("FLOP_PROBE_RUNTIME")
        .map_or_else(|| workspace.join("flop-runtime"), PathBuf::from);
    let root = workspace.join("target/compile-probe");
    let target = root.join("target");
    std::fs::create_dir_all(&root).expect("probe root");
    // The workspace's lock file, so that the probes build offline from the same versions.
    let lock = std::fs::read_to_string(workspace.join("Cargo.lock")).expect("Cargo.lock");
    println!(
        "{:<12} {:>3} {:>3} {:>12} {:>12}",
        "plant", "n", "m", "debug [s]", "release [s]"
    );
    // `FLOP_PROBES=sum,cartpole` measures only the plants whose label starts so.
    let only: Option<Vec<String>> = std::env::var("FLOP_PROBES")
        .ok()
        .map(|v| v.split(',').map(str::to_string).collect());
    for plant in sources::plants() {
        if let Some(only) = &only {
            if !only.iter().any(|p| plant.label.starts_with(p.as_str())) {
                continue;
            }
        }
        let crate_name = format!("probe_{}", plant.label);
        let main = probe_main(
            &plant.type_name,
            &plant.tokens.to_string(),
            plant.n,
            plant.m,
        );
        let dir = write_probe(&root, &runtime, &crate_name, &main);
        std::fs::write(dir.join("Cargo.lock"), &lock).expect("probe lock file");
        let timed = rebuild(&dir, &target, false)
            .and_then(|debug| rebuild(&dir, &target, true).map(|release| (debug, release)));
        match timed {
            Ok((debug, release)) => println!(
                "{:<12} {:>3} {:>3} {:>12.2} {:>12.2}",
                plant.label, plant.n, plant.m, debug, release
            ),
            Err(e) => println!("{:<12} failed: {}", plant.label, summary(&e)),
        }
    }
}
