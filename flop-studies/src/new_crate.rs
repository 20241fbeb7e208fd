//! `flop new NAME`: a crate of the user's own, ready to build: one `plant!`, a closed
//! loop that writes its trajectory and a plot, a snapshot test of the code `plant!`
//! generates for it, the profiles a control loop needs, and a README with the two
//! commands.
//!
//! The files are written whole into a directory that must be new or empty, and the
//! snapshot is made here by the same steps the crate's test takes (parse the plant's
//! file, expand its `plant!` with the macro's engine, format with prettyplease), so the
//! test passes as generated and fails when the generated code changes.

use std::path::{Path, PathBuf};

/// The plant of the template: a pendulum driven by a torque-limited motor, taken to a
/// target angle past a soft wall. (The file is the user's to change.)
const PLANT: &str = r#"//! The plant: change it, and `cargo insta review` (or `INSTA_UPDATE=always cargo
//! test`) shows how the generated code changed.

flop_runtime::plant! {
    /// A pendulum on a motor: J θ̈ = τ − b θ̇ − m g l sin θ, θ = 0 hanging.
    pub Pendulum {
        params {
            /// Inertia about the shaft, kg m².
            inertia: 0.05,
            /// Mass, kg.
            mass: 0.5,
            /// Distance of the mass from the shaft, m.
            length: 0.3,
            /// Viscous friction, N m s.
            friction: 0.02,
            /// Gravity, m/s².
            g: 9.81,
            /// The soft wall's angle, rad.
            wall: 2.2,
        }
        state {
            /// Angle from hanging, rad.
            theta,
            /// Rate, rad/s.
            omega,
        }
        input {
            /// Motor torque, N m.
            torque,
        }
        dynamics {
            der(theta) = omega;
            der(omega) = (torque - friction * omega - mass * g * length * theta.sin()) / inertia;
        }
        cost {
            target { theta: 2.0, omega: 0.0 }
            Q = diag(40.0, 1.0);
            R = diag(1.0);
            // Kept below the wall: a penalty LQR cannot express.
            penalty wall_term = 0.5 * (25.0 * (theta - wall)).exp();
            dtau = 0.08;
        }
    }
}
"#;

const LIB: &str = r#"//! The crate's plant and its closed loop.

mod plant;
pub use plant::Pendulum;

use flop_runtime::local_loop::local_loop;
use flop_runtime::{simulate, FlopController, Plant, SVector, SimConfig, Trajectory};

/// The motor's torque limit, N m.
pub const TORQUE_LIMIT: f64 = 2.0;

/// The control period, s (1 kHz).
pub const PERIOD: f64 = 1e-3;

/// Why a run could not be flown.
pub type Error = Box<dyn std::error::Error>;

/// The pendulum taken from hanging to its target in `seconds`, under FLOP with the
/// torque limit; the linearised loop's warnings are returned with the run.
pub fn fly(seconds: f64) -> Result<(Trajectory<2, 1>, Vec<String>), Error> {
    let plant = Pendulum::default();
    let cost = Pendulum::default_cost();
    let mut controller = FlopController::new(plant, cost)?;
    let limit = SVector::from([TORQUE_LIMIT]);
    controller.set_input_limits(-limit, limit)?;
    let warnings = local_loop(&controller)?.warnings(Some(PERIOD));
    let mut config = SimConfig::new(seconds, PERIOD / 2.0);
    config.control_period = PERIOD;
    let x0 = SVector::from([0.0, 0.0]);
    let trajectory = simulate(&plant, &mut controller, x0, &cost, &SVector::zeros(), &config)
        .map_err(|failure| failure.to_string())?;
    Ok((trajectory, warnings))
}
"#;

const MAIN: &str = r#"//! `cargo run --release`: flies the closed loop, prints a summary, and writes
//! `out/run.csv` and `out/run.svg`.

use plotters::prelude::*;
use flop_runtime::Plant;
use NAME_SNAKE::{fly, Pendulum};

fn main() -> Result<(), NAME_SNAKE::Error> {
    let (run, warnings) = fly(5.0)?;
    for warning in &warnings {
        eprintln!("warning: {warning}");
    }
    let end = run.x.last().ok_or("an empty run")?;
    let peak = run.x.iter().map(|x| x[0]).fold(f64::NEG_INFINITY, f64::max);
    println!(
        "after {:.1} s: θ = {:.4} rad (target 2), peak θ {:.4} rad (wall {}), J = {:.3}",
        run.t.last().copied().unwrap_or(0.0),
        end[0],
        peak,
        Pendulum::default().params.wall,
        run.final_cost()
    );
    std::fs::create_dir_all("out")?;
    let csv = std::io::BufWriter::new(std::fs::File::create("out/run.csv")?);
    run.write_csv(csv, &Pendulum::STATE_NAMES, &Pendulum::INPUT_NAMES)?;
    let svg = SVGBackend::new("out/run.svg", (800, 400)).into_drawing_area();
    svg.fill(&WHITE)?;
    let t_end = run.t.last().copied().unwrap_or(1.0);
    let mut chart = ChartBuilder::on(&svg)
        .caption("θ (rad) and τ (N m)", ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(0.0..t_end, -2.5..2.5)?;
    chart.configure_mesh().x_desc("t (s)").draw()?;
    // Every 10th sample: 1 ms is finer than a plot shows.
    chart.draw_series(LineSeries::new(
        run.t.iter().zip(&run.x).step_by(10).map(|(t, x)| (*t, x[0])),
        &BLUE,
    ))?;
    chart.draw_series(LineSeries::new(
        run.t.iter().zip(&run.u).step_by(10).map(|(t, u)| (*t, u[0])),
        &RED,
    ))?;
    svg.present()?;
    println!("wrote out/run.csv and out/run.svg");
    Ok(())
}
"#;

const TEST_LOOP: &str = r#"//! The closed loop meets its requirements.

use NAME_SNAKE::{fly, Pendulum, TORQUE_LIMIT};

#[test]
fn the_pendulum_settles_at_its_target_below_the_wall_within_the_torque_limit() {
    let (run, warnings) = fly(5.0).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    let end = run.x.last().unwrap();
    assert!((end[0] - 2.0).abs() < 5e-3, "θ = {}", end[0]);
    let wall = Pendulum::default().params.wall;
    assert!(run.x.iter().all(|x| x[0] < wall), "past the wall");
    assert!(run.u.iter().all(|u| u[0].abs() <= TORQUE_LIMIT));
}
"#;

const TEST_GENERATED: &str = r#"//! The code `plant!` generates for `src/plant.rs`, as a snapshot: a change in the plant,
//! or in flop, shows up here as a diff to review (`cargo insta review`).

#[test]
fn generated_code() {
    let source = std::fs::read_to_string("src/plant.rs").unwrap();
    let file = syn::parse_file(&source).unwrap();
    let tokens = file
        .items
        .iter()
        .find_map(|item| match item {
            syn::Item::Macro(m) => Some(m.mac.tokens.clone()),
            _ => None,
        })
        .expect("src/plant.rs holds a plant! invocation");
    let expanded: syn::File = syn::parse2(flop_engine::expand(tokens)).unwrap();
    insta::assert_snapshot!("generated_code", prettyplease::unparse(&expanded));
}
"#;

const README: &str = r#"# NAME

A FLOP controller for a plant of your own, made by `flop new NAME`: a pendulum on a
torque-limited motor (`src/plant.rs`), taken to 2 rad past a soft wall by the controller
`plant!` generates for it (`src/lib.rs`).

```sh
cargo run --release   # the closed loop: a summary, out/run.csv and out/run.svg
cargo test            # its requirements, and a snapshot of the generated code
```

Change the plant in `src/plant.rs` (the DSL: flop's `docs/dsl.md`; tuning: `docs/tuning.md`),
then `cargo test`: the snapshot test shows the new generated code as a diff; accept it
with `cargo insta review` (`cargo install cargo-insta`) or `INSTA_UPDATE=always cargo test`.

`Cargo.toml` builds the crate at opt-level 1 and its dependencies at 2 even in debug: at
opt-level 0 a control loop runs about 80 times slower than in release.
"#;

fn cargo_toml(name: &str, flop: &Path) -> String {
    let flop = flop.display();
    format!(
        r#"[package]
name = "{name}"
version = "0.1.0"
edition = "2021"
license = "MIT OR Apache-2.0"
publish = false

[dependencies]
flop-runtime = {{ path = "{flop}/flop-runtime" }}
plotters = {{ version = "0.3", default-features = false, features = ["svg_backend", "line_series"] }}

[dev-dependencies]
flop-engine = {{ path = "{flop}/flop-macros/engine" }}
insta = "1"
prettyplease = "0.2"
syn = {{ version = "2", features = ["full"] }}

# A control loop at opt-level 0 runs about 80 times slower than in release: even a
# debug build optimises the crate a little and its dependencies fully (and keeps line
# tables for backtraces, not full debug information, which makes linking slow).
[profile.dev]
opt-level = 1
debug = "line-tables-only"

[profile.dev.package."*"]
opt-level = 2
debug = false

# A crate of its own, wherever it is created (inside another workspace too).
[workspace]
"#
    )
}

/// Why `flop new` refused.
#[derive(Debug, thiserror::Error)]
pub enum NewError {
    /// The name cannot be a crate's.
    #[error("`{0}` is not a crate name: use lower-case letters, digits, `-` and `_`, starting with a letter (e.g. `my-plant`)")]
    BadName(String),
    /// The directory holds files already.
    #[error("{0} exists and is not empty: choose another name or --dir")]
    NotEmpty(PathBuf),
    /// No flop checkout to depend on.
    #[error("no flop checkout at {0} (no flop-runtime/Cargo.toml there): pass --flop PATH, the directory that holds flop-runtime")]
    NoFlop(PathBuf),
    /// The template's plant did not expand (a defect of flop, not of the user).
    #[error("the template's plant does not expand: {0}")]
    Template(String),
    /// A file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

/// The checkout this program was built from: the parent of `flop-studies`.
pub fn default_flop() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// The formatted code `plant!` generates for the first `plant!` item of `source`:
/// what the template's snapshot test computes, by the same steps.
pub fn generated_code(source: &str) -> Result<String, String> {
    let file = syn::parse_file(source).map_err(|e| e.to_string())?;
    let tokens = file
        .items
        .iter()
        .find_map(|item| match item {
            syn::Item::Macro(m) => Some(m.mac.tokens.clone()),
            _ => None,
        })
        .ok_or("no plant! invocation")?;
    let expanded: syn::File =
        syn::parse2(flop_engine::expand(tokens)).map_err(|e| e.to_string())?;
    Ok(prettyplease::unparse(&expanded))
}

/// Writes the crate `name` into `dir`, depending on the flop checkout `flop` by path;
/// returns the files written, relative to `dir`.
pub fn create(name: &str, dir: &Path, flop: &Path) -> Result<Vec<PathBuf>, NewError> {
    let valid = name.chars().next().is_some_and(|c| c.is_ascii_lowercase())
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_')
        && name.len() <= 64;
    if !valid {
        return Err(NewError::BadName(name.to_string()));
    }
    if !flop.join("flop-runtime/Cargo.toml").is_file() {
        return Err(NewError::NoFlop(flop.to_path_buf()));
    }
    let flop = flop.canonicalize().map_err(|source| NewError::Io {
        path: flop.to_path_buf(),
        source,
    })?;
    if dir.exists() {
        let mut entries = std::fs::read_dir(dir).map_err(|source| NewError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        if entries.next().is_some() {
            return Err(NewError::NotEmpty(dir.to_path_buf()));
        }
    }
    let snake = name.replace('-', "_");
    let snapshot = generated_code(PLANT).map_err(NewError::Template)?;
    let snap = format!(
        "---\nsource: tests/generated.rs\nexpression: \"prettyplease::unparse(&expanded)\"\n---\n{snapshot}"
    );
    let files: Vec<(&str, String)> = vec![
        ("Cargo.toml", cargo_toml(name, &flop)),
        ("README.md", README.replace("NAME", name)),
        ("src/plant.rs", PLANT.to_string()),
        ("src/lib.rs", LIB.to_string()),
        ("src/main.rs", MAIN.replace("NAME_SNAKE", &snake)),
        (
            "tests/closed_loop.rs",
            TEST_LOOP.replace("NAME_SNAKE", &snake),
        ),
        ("tests/generated.rs", TEST_GENERATED.to_string()),
        ("tests/snapshots/generated__generated_code.snap", snap),
        (".gitignore", "/target\n/out\n".to_string()),
    ];
    // The checkout's lock file, so the crate builds with the versions flop is tested
    // with (and offline, where those are in the cache); cargo drops what it does not use.
    let mut written = Vec::new();
    let lock = flop.join("Cargo.lock");
    let mut all = files;
    if let Ok(text) = std::fs::read_to_string(&lock) {
        all.push(("Cargo.lock", text));
    }
    for (path, text) in all {
        let full = dir.join(path);
        if let Some(parent) = full.parent() {
            std::fs::create_dir_all(parent).map_err(|source| NewError::Io {
                path: parent.to_path_buf(),
                source,
            })?;
        }
        crate::files::write_atomic(&full, text.as_bytes()).map_err(|message| NewError::Io {
            path: full.clone(),
            source: std::io::Error::other(message),
        })?;
        written.push(PathBuf::from(path));
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_template_s_plant_expands_and_bad_names_and_full_directories_are_refused() {
        let code = generated_code(PLANT).unwrap();
        assert!(
            code.contains("impl ::flop_runtime::Plant<2, 1> for Pendulum"),
            "{code}"
        );
        for bad in ["", "My-Plant", "1plant", "a plant", "plant!"] {
            assert!(matches!(
                create(bad, Path::new("/nonexistent"), &default_flop()),
                Err(NewError::BadName(_))
            ));
        }
        assert!(matches!(
            create("ok", Path::new("/nonexistent"), Path::new("/nonexistent")),
            Err(NewError::NoFlop(_))
        ));
        assert!(matches!(
            create("ok", &default_flop(), &default_flop()),
            Err(NewError::NotEmpty(_))
        ));
    }
}
