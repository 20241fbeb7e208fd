//! The `flop` command line as a user meets it: each subcommand, and each class of bad
//! scenario file (the message names the file, line and key; nothing is written).

use std::path::PathBuf;
use std::process::{Command, Output};

fn flop(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flop"))
        .args(args)
        .output()
        .expect("flop runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The scenario files committed for `model` (`docs/models/MODEL/scenarios/*.toml`),
/// sorted.
fn committed_scenarios(model: &str) -> Vec<PathBuf> {
    let files = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../docs/models")
        .join(model)
        .join("scenarios");
    let mut names: Vec<PathBuf> = std::fs::read_dir(&files)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    names.sort();
    names
}

/// A fresh directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("flop-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn list_shows_every_model() {
    let out = flop(&["list"]);
    assert!(out.status.success());
    let s = text(&out.stdout);
    assert!(
        s.contains("scalar") && s.contains("§2.5") && s.contains("cartpole") && s.contains("theta"),
        "{s}"
    );
    assert!(
        s.contains("cruise") && s.contains("bike") && s.contains("steer_cmd, c_r, c_f"),
        "{s}"
    );
}

#[test]
fn the_car_points_at_its_program() {
    let out = flop(&["run", "bike"]);
    assert!(!out.status.success());
    assert!(
        text(&out.stderr).contains("cargo run --release -p models --bin car"),
        "{}",
        text(&out.stderr)
    );
    let out = flop(&["expand", "bike"]);
    assert!(out.status.success());
    assert!(text(&out.stdout).contains("impl ::flop_runtime::Plant<9, 3> for Bike"));
}

#[test]
fn run_prints_the_summary_and_writes_the_trajectory() {
    let dir = scratch("run");
    let out = flop(&["run", "scalar", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    assert!(
        s.contains("0.78949") && s.contains("1.381") && s.contains("3.6269"),
        "{s}"
    );
    let csv = std::fs::read_to_string(dir.join("scalar/run.csv")).unwrap();
    assert!(csv.starts_with("t,x,u,J,phase\n"));
    assert_eq!(csv.lines().count(), 5002);
    for plot in ["run_x.svg", "run_u.svg"] {
        let svg = std::fs::read_to_string(dir.join("scalar").join(plot)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("polyline"),
            "{plot}"
        );
    }
}

#[test]
fn print_config_round_trips() {
    let dir = scratch("roundtrip");
    let out = flop(&["run", "scalar", "--print-config"]);
    assert!(out.status.success());
    let config = dir.join("scalar.toml");
    std::fs::write(&config, &out.stdout).unwrap();
    let a = flop(&["run", "scalar", "--out", dir.to_str().unwrap()]);
    let b = flop(&[
        "run",
        "scalar",
        "--config",
        config.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(b.status.success(), "{}", text(&b.stderr));
    assert_eq!(text(&a.stdout), text(&b.stdout));
}

#[test]
fn a_config_changes_the_run() {
    let dir = scratch("tuned");
    let config = dir.join("tuned.toml");
    std::fs::write(
        &config,
        "# a longer horizon, a tuned dtau\ndtau = 0.3942\nhorizon = 6.0\n",
    )
    .unwrap();
    let out = flop(&[
        "run",
        "scalar",
        "--config",
        config.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("0.754"), "{}", text(&out.stdout));
}

/// Each class of bad file: the error names file, line and key, and no output appears.
#[test]
fn bad_configs_are_reported_with_file_line_and_key_and_write_nothing() {
    let cases: &[(&str, &str, usize, &str, &str)] = &[
        (
            "unknown",
            "horizon = 5.0\nbogus = 1\n",
            2,
            "bogus",
            "unknown field",
        ),
        (
            "type",
            "# comment\nhorizon = \"long\"\n",
            2,
            "horizon",
            "invalid type",
        ),
        ("length", "q = [1.0, 2.0]\n", 1, "q", "needs 1 entries"),
        ("dtau", "\n\ndtau = -0.1\n", 3, "dtau", "> 0"),
        (
            "tiny_dtau",
            "dtau = 1e-310\n",
            1,
            "dtau",
            "1/dtau is finite",
        ),
        ("weight", "r = [-1.0]\n", 1, "r", "≥ 0"),
        (
            "period",
            "step = 0.001\ncontrol_period = 0.0015\n",
            2,
            "control_period",
            "whole multiple",
        ),
        (
            "limits",
            "u_min = [2.0]\nu_max = [1.0]\n",
            1,
            "u_min",
            "above",
        ),
        ("syntax", "horizon = = 5\n", 1, "horizon", ""),
        (
            "unclosed",
            "q = [1.0\nhorizon = 5.0\n",
            1,
            "q",
            "not closed",
        ),
    ];
    for (name, body, line, key, words) in cases {
        let dir = scratch(name);
        let config = dir.join("bad.toml");
        std::fs::write(&config, body).unwrap();
        let out_dir = dir.join("out");
        let out = flop(&[
            "run",
            "scalar",
            "--config",
            config.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        let err = text(&out.stderr);
        assert!(!out.status.success(), "{name}: accepted");
        let place = format!("{}:{line}", config.display());
        assert!(err.contains(&place), "{name}: no `{place}` in: {err}");
        assert!(err.contains(key), "{name}: no key `{key}` in: {err}");
        assert!(err.contains(words), "{name}: no `{words}` in: {err}");
        assert!(
            !out_dir.exists(),
            "{name}: output written despite the error"
        );
    }
}

#[test]
fn expand_prints_the_generated_plant() {
    let out = flop(&["expand", "cartpole"]);
    assert!(out.status.success());
    let s = text(&out.stdout);
    assert!(
        s.contains("impl ::flop_runtime::Plant<4, 1> for CartPole"),
        "{s}"
    );
    assert!(s.contains("fn fused("));
}

#[test]
fn unknown_models_and_missing_scenarios_are_errors() {
    let out = flop(&["run", "submarine"]);
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains(
        "unknown model `submarine`; the models are: scalar, cartpole, car, cruise, bike, catamaran, rocket, microrobot"
    ));
    let out = flop(&["run", "rocket", "--scenario", "upside-down"]);
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains(
        "unknown rocket scenario `upside-down`; the scenarios are: calm, wind-50, wind-70, wind-90, tilted, descent, descent-wind-50"
    ));
    let out = flop(&["run", "cartpole", "--scenario", "upside-down"]);
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains(
        "unknown cart-pole scenario `upside-down`; the scenarios are: hanging, horizontal, perturbed, impulse"
    ));
    let out = flop(&["run", "scalar", "--scenario", "hanging"]);
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains("unknown scalar scenario `hanging`"));
}

#[test]
fn run_cartpole_swings_up_and_writes_plots() {
    let dir = scratch("cartpole-run");
    let out = flop(&["run", "cartpole", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    // Case 1's figures (docs/models/cartpole.md).
    assert!(
        s.contains("9.36") && s.contains("yes") && s.contains("1.230"),
        "{s}"
    );
    let csv = std::fs::read_to_string(dir.join("cartpole/run.csv")).unwrap();
    assert!(
        csv.starts_with("t,x,theta,v,omega,force,J,phase\n"),
        "{csv:.60}"
    );
    for plot in ["run_theta.svg", "run_x.svg", "run_u.svg"] {
        let svg = std::fs::read_to_string(dir.join("cartpole").join(plot)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("polyline"),
            "{plot}"
        );
    }
}

#[test]
fn cartpole_scenarios_and_config_files() {
    let dir = scratch("cartpole-scenarios");
    let out = flop(&[
        "run",
        "cartpole",
        "--scenario",
        "horizontal",
        "--print-config",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let toml = text(&out.stdout);
    assert!(toml.contains("1.5707963267948966"), "{toml}");
    // A vector of the wrong length names its line and key, and nothing is written.
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "horizon = 5.0\nq = [1.0, 2.0]\n").unwrap();
    let out_dir = dir.join("out");
    let out = flop(&[
        "run",
        "cartpole",
        "--config",
        bad.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let e = text(&out.stderr);
    assert!(e.contains("bad.toml:2") && e.contains("`q`"), "{e}");
    assert!(!out_dir.exists());
    // A shorter horizon from a file: the pendulum is not up within 5 s.
    let short = dir.join("short.toml");
    std::fs::write(&short, "horizon = 5.0\n").unwrap();
    let out = flop(&[
        "run",
        "cartpole",
        "--config",
        short.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    assert!(s.contains("never") && s.contains(" no "), "{s}");
}

#[test]
fn compare_and_sweep_cartpole() {
    let dir = scratch("cartpole-compare");
    let out = flop(&["compare", "cartpole", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    assert!(
        s.contains("energy + LQR (eq 98)") && s.contains("4.118") && s.contains("1.230"),
        "{s}"
    );
    for f in [
        "compare_flop.csv",
        "compare_energy.csv",
        "compare_theta.svg",
    ] {
        assert!(dir.join("cartpole").join(f).exists(), "{f}");
    }
    let out = flop(&[
        "sweep",
        "cartpole",
        "--runs",
        "20",
        "--seed",
        "0",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    assert!(s.contains("20 of 20 (100.0 %)"), "{s}");
    let csv = std::fs::read_to_string(dir.join("cartpole/sweep_campaign.csv")).unwrap();
    assert_eq!(csv.lines().count(), 21);
    assert!(dir.join("cartpole/sweep_campaign_travel.svg").exists());
}

#[test]
fn compare_runs_flop_and_lqr_on_one_scenario() {
    let dir = scratch("compare");
    let out = flop(&["compare", "scalar", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    assert!(
        s.contains("FLOP dtau = 0.2962")
            && s.contains("0.78949")
            && s.contains("LQR at x_T")
            && s.contains("0.76060"),
        "{s}"
    );
    for f in [
        "compare_flop.csv",
        "compare_lqr.csv",
        "compare_x.svg",
        "compare_u.svg",
    ] {
        assert!(dir.join("scalar").join(f).exists(), "{f}");
    }
}

#[test]
fn sweep_is_seeded_and_reproducible() {
    let dir = scratch("sweep");
    let args = |seed: &'static str| ["sweep", "scalar", "--runs", "50", "--seed", seed, "--out"];
    let run = |seed: &'static str| {
        let mut a: Vec<&str> = args(seed).to_vec();
        let d = dir.join(seed);
        let d = d.to_str().unwrap().to_string();
        a.push(&d);
        let out = flop(&a);
        assert!(out.status.success(), "{}", text(&out.stderr));
        (
            text(&out.stdout)
                .lines()
                .filter(|l| !l.starts_with("wrote"))
                .collect::<Vec<_>>()
                .join("\n"),
            std::fs::read_to_string(dir.join(seed).join("scalar/sweep.csv")).unwrap(),
        )
    };
    let (a, csv_a) = run("3");
    let (b, csv_b) = run("3");
    let (_, csv_c) = run("4");
    assert!(a.contains("50 runs") && a.contains("settled"), "{a}");
    assert_eq!(csv_a, csv_b, "same seed, same campaign");
    assert_eq!(a, b, "same seed, same summary");
    assert_ne!(csv_a, csv_c);
    assert_eq!(csv_a.lines().count(), 51);
    assert!(dir.join("3/scalar/sweep_J.svg").exists());
}

#[test]
fn tune_lowers_j_and_writes_a_config_that_runs() {
    let dir = scratch("tune");
    let out = flop(&[
        "tune",
        "scalar",
        "--iterations",
        "25",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    let j = |label: &str| -> f64 {
        let line = s.lines().find(|l| l.starts_with(label)).expect(label);
        line.split_whitespace().last().unwrap().parse().unwrap()
    };
    let (start, tuned) = (j("start"), j("tuned"));
    // From g0 (J 0.78949) the search reaches the neighbourhood of the best of the grid
    // sweep (J 0.75427 at dtau 0.3942, docs/models/scalar.md).
    assert!((start - 0.78949).abs() < 1e-5, "{s}");
    assert!(tuned < 0.7560 && tuned <= start, "{s}");
    let config = dir.join("scalar/tuned.toml");
    let toml = std::fs::read_to_string(&config).unwrap();
    assert!(toml.contains("dtau = 0.3"), "{toml}");
    let run = flop(&[
        "run",
        "scalar",
        "--config",
        config.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", text(&run.stderr));
    let r = text(&run.stdout);
    assert!(r.contains(&format!("{tuned:.5}")), "{r}\n{s}");
}

/// `flop run … | head -0`: printing into a closed pipe ends the printing, not the run:
/// every file is written and `flop` ends with success (issue 20, item 5.6).
#[test]
fn a_closed_stdout_ends_the_printing_but_not_the_files() {
    use std::process::Stdio;
    for (command, files) in [
        ("run", &["run.csv", "run_x.svg", "run_u.svg"][..]),
        (
            "compare",
            &[
                "compare_flop.csv",
                "compare_lqr.csv",
                "compare_x.svg",
                "compare_u.svg",
            ][..],
        ),
    ] {
        let dir = scratch(&format!("closed-stdout-{command}"));
        let mut child = Command::new(env!("CARGO_BIN_EXE_flop"))
            .args([command, "scalar", "--out", dir.to_str().unwrap()])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("flop runs");
        // Close the reading end at once, as `| head -0` would.
        drop(child.stdout.take());
        let out = child.wait_with_output().expect("flop ends");
        let err = text(&out.stderr);
        assert!(!err.contains("panicked"), "{command}: {err}");
        assert_eq!(out.status.code(), Some(0), "{command}: {err}");
        for f in files {
            assert!(dir.join("scalar").join(f).exists(), "{command}: no {f}");
        }
    }
}

/// The files an output directory holds, sorted (hidden temporary files included).
fn files_in(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

#[test]
fn a_sweep_of_no_runs_is_refused_and_writes_nothing() {
    for model in ["scalar", "cartpole"] {
        let dir = scratch(&format!("sweep-0-{model}"));
        let out_dir = dir.join("out");
        let out = flop(&[
            "sweep",
            model,
            "--runs",
            "0",
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(!out.status.success(), "{model}: accepted");
        let err = text(&out.stderr);
        assert!(
            err.contains("--runs 0") && err.contains("at least 1 run"),
            "{model}: {err}"
        );
        assert!(!text(&out.stdout).contains("NaN"), "{model}");
        assert!(!out_dir.exists(), "{model}: output written");
    }
}

#[test]
fn a_tune_of_no_iterations_is_refused_and_writes_nothing() {
    let dir = scratch("tune-0");
    let out_dir = dir.join("out");
    let out = flop(&[
        "tune",
        "scalar",
        "--iterations",
        "0",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(!out.status.success(), "accepted: {}", text(&out.stdout));
    let err = text(&out.stderr);
    assert!(
        err.contains("--iterations 0") && err.contains("at least 1 iteration"),
        "{err}"
    );
    assert!(!out_dir.exists(), "output written");
}

#[test]
fn a_tune_whose_every_run_fails_is_an_error_and_writes_no_tuned_toml() {
    let dir = scratch("tune-failed");
    // 10 ms: the scalar plant settles in no Δτ.
    let config = dir.join("short.toml");
    std::fs::write(
        &config,
        "horizon = 0.01
",
    )
    .unwrap();
    let out = flop(&[
        "tune",
        "scalar",
        "--config",
        config.to_str().unwrap(),
        "--iterations",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(!out.status.success(), "accepted: {}", text(&out.stdout));
    let err = text(&out.stderr);
    assert!(
        err.contains("closed-loop runs failed") && err.contains("no tuned.toml"),
        "{err}"
    );
    assert_eq!(files_in(&dir.join("scalar")), Vec::<String>::new());
}

#[test]
fn a_step_longer_than_the_horizon_is_refused() {
    let dir = scratch("step-horizon");
    let out_dir = dir.join("out");
    for (name, body, line, key, step, horizon) in [
        (
            "step.toml",
            "horizon = 0.01\nstep = 0.1\ncontrol_period = 0.1\n",
            2,
            "step",
            "0.1",
            "0.01",
        ),
        // The default step is 1 ms.
        (
            "horizon.toml",
            "horizon = 0.0005\n",
            1,
            "horizon",
            "0.001",
            "0.0005",
        ),
    ] {
        let config = dir.join(name);
        std::fs::write(&config, body).unwrap();
        let out = flop(&[
            "run",
            "scalar",
            "--config",
            config.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(!out.status.success(), "{name}: accepted");
        let err = text(&out.stderr);
        let place = format!("{}:{line}:", config.display());
        assert!(
            err.contains(&place) && err.contains(&format!("key `{key}`")),
            "{name}: {err}"
        );
        assert!(
            err.contains(&format!(
                "the step {step} s is longer than the horizon {horizon} s"
            )),
            "{name}: {err}"
        );
        assert!(!out_dir.exists(), "{name}: output written");
    }
}

#[test]
fn an_unwritable_out_is_found_before_the_run() {
    let dir = scratch("unwritable");
    // A file where the output directory should be: nothing can be written under it.
    let blocked = dir.join("file");
    std::fs::write(&blocked, "").unwrap();
    let out_dir = blocked.join("out");
    for args in [
        &["run", "cartpole"][..],
        &["sweep", "scalar", "--runs", "2"][..],
        &["tune", "scalar", "--iterations", "1"][..],
    ] {
        let mut a = args.to_vec();
        a.extend(["--out", out_dir.to_str().unwrap()]);
        let start = std::time::Instant::now();
        let out = flop(&a);
        assert!(!out.status.success(), "{args:?}: accepted");
        let err = text(&out.stderr);
        assert!(
            err.contains("cannot create the output directory") && err.contains("--out"),
            "{args:?}: {err}"
        );
        // Found before the run: nothing was simulated, nothing printed.
        assert_eq!(text(&out.stdout), "", "{args:?}");
        assert!(start.elapsed().as_secs_f64() < 5.0, "{args:?}");
    }
}

#[test]
fn a_failed_plot_leaves_none_of_the_runs_files() {
    let dir = scratch("failed-plot");
    // A directory where run_u.svg goes: that file cannot be put in place.
    std::fs::create_dir_all(dir.join("scalar/run_u.svg/in-the-way")).unwrap();
    let out = flop(&["run", "scalar", "--out", dir.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = text(&out.stderr);
    assert!(err.contains("run_u.svg"), "{err}");
    // Neither the CSV nor the other plot, nor a temporary file.
    assert_eq!(files_in(&dir.join("scalar")), ["run_u.svg"]);
}

#[test]
fn an_unclosed_array_is_reported_where_it_opens() {
    let dir = scratch("unclosed-array");
    let config = dir.join("bad.toml");
    std::fs::write(&config, "q = [1.0\nhorizon = 5.0\n").unwrap();
    let out_dir = dir.join("out");
    let out = flop(&[
        "run",
        "scalar",
        "--config",
        config.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = text(&out.stderr);
    let place = format!("{}:1:5: key `q`", config.display());
    assert!(err.contains(&place), "no `{place}` in: {err}");
    assert!(
        err.contains("not closed") && err.contains("`]`") && !err.contains("`horizon`"),
        "{err}"
    );
    assert!(!out_dir.exists());
}

#[test]
fn huge_numbers_are_printed_compactly() {
    let dir = scratch("huge");
    let config = dir.join("huge.toml");
    std::fs::write(&config, "dtau = 1e308\n").unwrap();
    let out = flop(&[
        "run",
        "scalar",
        "--config",
        config.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    assert!(s.contains("dtau = 1e308"), "{s}");
    let longest = s.lines().map(|l| l.chars().count()).max().unwrap_or(0);
    assert!(longest < 100, "a line of {longest} characters: {s}");
}

#[test]
fn expand_prints_the_plants_of_a_users_file() {
    let dir = scratch("expand_file");
    let file = dir.join("my_plant.rs");
    std::fs::write(
        &file,
        "use flop_runtime::plant;\n\
         plant! { pub Mine { state { x } input { u } dynamics { der(x) = -x + u; } \
         cost { Q = diag(1.0); R = diag(1.0); dtau = 0.5; } } }\n\
         mod more { flop_runtime::plant! { Other { state { y } input { v } \
         dynamics { der(y) = v; } cost { Q = diag(1.0); R = diag(1.0); dtau = 0.5; } } } }\n",
    )
    .unwrap();
    let path = file.to_str().unwrap();
    let out = flop(&["expand", "--file", path]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let s = text(&out.stdout);
    assert!(
        s.contains("impl ::flop_runtime::Plant<1, 1> for Mine"),
        "{s}"
    );
    assert!(
        s.contains("impl ::flop_runtime::Plant<1, 1> for Other"),
        "{s}"
    );
    // One plant by name; an unknown name lists the plants.
    let out = flop(&["expand", "--file", path, "Other"]);
    assert!(out.status.success());
    assert!(!text(&out.stdout).contains("for Mine"));
    let out = flop(&["expand", "--file", path, "Nope"]);
    assert!(!out.status.success());
    assert!(
        text(&out.stderr).contains("`Mine`, `Other`"),
        "{}",
        text(&out.stderr)
    );
    // A plant with a mistake: its error, at its line and column.
    let bad = dir.join("bad.rs");
    std::fs::write(
        &bad,
        "flop_runtime::plant! {\n    P {\n        state { x }\n        input { u }\n        dynamics { der(x) = y; }\n        cost { Q = diag(1.0); R = diag(1.0); dtau = 0.5; }\n    }\n}\n",
    )
    .unwrap();
    let out = flop(&["expand", "--file", bad.to_str().unwrap()]);
    assert!(!out.status.success());
    let e = text(&out.stderr);
    assert!(
        e.contains("unknown name `y`") && e.contains("line 5, column 29"),
        "{e}"
    );
    // No file, not Rust, no plant: clear errors.
    let out = flop(&["expand", "--file", dir.join("missing.rs").to_str().unwrap()]);
    assert!(!out.status.success() && text(&out.stderr).contains("missing.rs"));
    let out = flop(&["expand"]);
    assert!(!out.status.success() && text(&out.stderr).contains("--file"));
}

/// Runs `flop run cartpole` with the scenario file `body`, returning the output and
/// whether anything was written.
fn run_cartpole_with(name: &str, body: &str) -> (Output, PathBuf, bool) {
    let dir = scratch(name);
    let config = dir.join("plant.toml");
    std::fs::write(&config, body).unwrap();
    let out_dir = dir.join("out");
    let out = flop(&[
        "run",
        "cartpole",
        "--config",
        config.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let written = out_dir.exists();
    (out, config, written)
}

#[test]
fn print_config_writes_the_plant_parameters_s_the_lag_and_the_pendulum() {
    let out = flop(&["run", "cartpole", "--print-config"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let toml = text(&out.stdout);
    for line in [
        "s = [\n    24.0,\n    100.0,\n    22.0,\n    5.0,\n]",
        "actuator_lag = [0.1]",
        "pendulum = \"point_mass\"",
        "[params]",
        "m_cart = 1.0",
        "m_pole = 0.1",
        "l = 0.5",
        "k1 = 80.0",
        "a1 = 0.125",
    ] {
        assert!(toml.contains(line), "no `{line}` in:\n{toml}");
    }
    // The table comes last, so that the keys above it stay top-level.
    assert!(toml.find("[params]") > toml.find("seed ="), "{toml}");
    // The printed file runs as the defaults do.
    let (b, _, _) = run_cartpole_with("cartpole-roundtrip", &toml);
    assert!(b.status.success(), "{}", text(&b.stderr));
    assert!(text(&b.stdout).contains("9.36") && text(&b.stdout).contains("1.230"));
    // The scalar plant has no parameters and no pendulum: an empty table, no key.
    let out = flop(&["run", "scalar", "--print-config"]);
    let toml = text(&out.stdout);
    assert!(
        toml.contains("[params]") && !toml.contains("pendulum"),
        "{toml}"
    );
}

#[test]
fn plant_parameters_s_lag_and_pendulum_change_the_cartpole_run() {
    let default = flop(&[
        "run",
        "cartpole",
        "--out",
        scratch("cp-default").to_str().unwrap(),
    ]);
    let default = text(&default.stdout);
    for (name, body, expect) in [
        ("cp-mass", "[params]\nm_cart = 2.0\n", "M = 2 kg"),
        ("cp-length", "params = { l = 1.0 }\n", "l = 1 m"),
        ("cp-potential", "[params]\nk1 = 60.0\na1 = 0.2\n", ""),
        ("cp-s", "s = [24.0, 100.0, 22.0, 8.0]\n", ""),
        ("cp-lag", "actuator_lag = [0.05]\n", "τ = 0.05 s"),
        ("cp-rod", "pendulum = \"rod\"\n", "rod"),
    ] {
        let (out, _, _) = run_cartpole_with(name, body);
        assert!(out.status.success(), "{name}: {}", text(&out.stderr));
        let s = text(&out.stdout);
        assert!(s.contains(expect), "{name}: no `{expect}` in {s}");
        // The figures row differs from the default's.
        let row = |t: &str| t.lines().last().unwrap_or("").to_string();
        assert_ne!(row(&s), row(&default), "{name} changed nothing");
    }
}

#[test]
fn bad_plant_parameters_name_the_file_line_key_and_the_valid_names() {
    let cases: &[(&str, &str, usize, &str, &str)] = &[
        (
            "unknown",
            "horizon = 30.0\n[params]\nm_kart = 2.0\n",
            3,
            "params.m_kart",
            "its parameters are: m_cart, m_pole, l, g, k1, k2, k3, a1, a2, a3",
        ),
        (
            "below-the-table",
            "[params]\nm_cart = 2.0\ndtau = 0.3\n",
            3,
            "params.dtau",
            "`dtau` is a scenario key: a key written after `[params]` belongs to that table",
        ),
        ("infinite", "[params]\nl = inf\n", 2, "params.l", "finite"),
        ("nan", "[params]\nk1 = nan\n", 2, "params.k1", "finite"),
        (
            "negative",
            "[params]\nm_pole = -0.1\n",
            2,
            "params.m_pole",
            "> 0",
        ),
        ("zero-width", "[params]\na2 = 0.0\n", 2, "params.a2", "> 0"),
        ("type", "[params]\nl = \"long\"\n", 2, "l", "invalid type"),
        ("s-length", "s = [1.0, 2.0]\n", 1, "`s`", "needs 4 entries"),
        ("s-negative", "s = [1.0, 2.0, 3.0, -4.0]\n", 1, "`s`", "≥ 0"),
        (
            "s-infinite",
            "s = [1.0, 2.0, 3.0, inf]\n",
            1,
            "`s`",
            "finite",
        ),
        ("lag", "actuator_lag = [-0.1]\n", 1, "actuator_lag", "≥ 0"),
        (
            "lag-inf",
            "actuator_lag = [inf]\n",
            1,
            "actuator_lag",
            "finite",
        ),
        (
            "pendulum",
            "\npendulum = \"chain\"\n",
            2,
            "pendulum",
            "the pendulums are: point_mass, rod",
        ),
    ];
    for (name, body, line, key, words) in cases {
        let (out, config, written) = run_cartpole_with(&format!("bad-param-{name}"), body);
        let err = text(&out.stderr);
        assert!(!out.status.success(), "{name}: accepted");
        let place = format!("{}:{line}", config.display());
        assert!(err.contains(&place), "{name}: no `{place}` in: {err}");
        assert!(err.contains(key), "{name}: no key `{key}` in: {err}");
        assert!(err.contains(words), "{name}: no `{words}` in: {err}");
        assert!(!written, "{name}: output written despite the error");
    }
    // The scalar plant has neither parameters nor a pendulum.
    for (body, line, words) in [
        ("[params]\nk = 1.0\n", 2, "this plant has no parameters"),
        ("pendulum = \"rod\"\n", 1, "no choice of pendulum"),
    ] {
        let dir = scratch("scalar-params");
        let config = dir.join("bad.toml");
        std::fs::write(&config, body).unwrap();
        let out_dir = dir.join("out");
        let out = flop(&[
            "run",
            "scalar",
            "--config",
            config.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(!out.status.success() && !out_dir.exists());
        let err = text(&out.stderr);
        let place = format!("bad.toml:{line}");
        assert!(err.contains(words) && err.contains(&place), "{err}");
    }
}

/// `flop sweep --shard i/n` then `flop merge`: the same files, bit for bit, and the same
/// statistics as one sweep of the whole campaign, for both models; shards given in any
/// order.
#[test]
fn shards_merge_into_the_whole_sweep_bit_for_bit() {
    let dir = scratch("shards");
    let path = |p: &str| dir.join(p).to_str().unwrap().to_string();
    for (model, runs, files) in [
        ("scalar", "23", &["sweep.csv", "sweep_J.svg"][..]),
        (
            "cartpole",
            "7",
            &[
                "sweep_campaign.csv",
                "sweep_campaign_time.svg",
                "sweep_campaign_travel.svg",
            ][..],
        ),
    ] {
        let whole = flop(&[
            "sweep",
            model,
            "--runs",
            runs,
            "--seed",
            "9",
            "--out",
            &path("whole"),
        ]);
        assert!(whole.status.success(), "{}", text(&whole.stderr));
        let mut shards = Vec::new();
        for i in [2, 0, 1] {
            let shard = format!("{i}/3");
            let out = flop(&[
                "sweep",
                model,
                "--runs",
                runs,
                "--seed",
                "9",
                "--shard",
                &shard,
                "--out",
                &path("parts"),
            ]);
            assert!(out.status.success(), "{}", text(&out.stderr));
            shards.push(path(&format!("parts/{model}/sweep_shard_{i}_of_3.csv")));
        }
        let mut args = vec!["merge", model];
        args.extend(shards.iter().map(String::as_str));
        let merged_dir = path("merged");
        args.extend(["--out", &merged_dir]);
        let merged = flop(&args);
        assert!(merged.status.success(), "{}", text(&merged.stderr));
        for f in files {
            let a = std::fs::read(dir.join("whole").join(model).join(f)).unwrap();
            let b = std::fs::read(dir.join("merged").join(model).join(f)).unwrap();
            assert!(a == b, "{model}: {f} differs");
        }
        let summary = |o: &Output| {
            text(&o.stdout)
                .lines()
                .filter(|l| !l.starts_with("wrote") && !l.contains("wall clock"))
                .collect::<Vec<_>>()
                .join("\n")
        };
        assert_eq!(summary(&whole), summary(&merged), "{model}");
    }
}

/// Every way of merging the wrong shards is an error that says which: a missing or
/// duplicated share, another model's or another scenario's shards, a file that is no
/// shard, a bad `--shard`.
#[test]
fn bad_merges_are_refused_with_the_reason() {
    let dir = scratch("bad-shards");
    let path = |p: &str| dir.join(p).to_str().unwrap().to_string();
    for i in 0..3 {
        let shard = format!("{i}/3");
        let out = flop(&[
            "sweep",
            "scalar",
            "--runs",
            "10",
            "--shard",
            &shard,
            "--out",
            &path("parts"),
        ]);
        assert!(out.status.success(), "{}", text(&out.stderr));
    }
    let shard = |i: usize| path(&format!("parts/scalar/sweep_shard_{i}_of_3.csv"));
    let config = path("other.toml");
    std::fs::write(&config, "dtau = 0.3\n").unwrap();
    let not_a_shard = path("other.toml");
    let out_dir = path("merged");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (vec![shard(0), shard(2)], "missing shards: 1/3"),
        (
            vec![shard(0), shard(0), shard(1), shard(2)],
            "both shard 0/3",
        ),
        (vec![not_a_shard], "not a shard file"),
    ];
    for (files, expected) in cases {
        let mut args = vec!["merge", "scalar"];
        args.extend(files.iter().map(String::as_str));
        args.extend(["--out", &out_dir]);
        let out = flop(&args);
        assert!(!out.status.success());
        assert!(
            text(&out.stderr).contains(expected),
            "{}",
            text(&out.stderr)
        );
    }
    let all = [shard(0), shard(1), shard(2)];
    let mut args = vec!["merge", "cartpole"];
    args.extend(all.iter().map(String::as_str));
    args.extend(["--out", &out_dir]);
    let out = flop(&args);
    assert!(text(&out.stderr).contains("a shard of `scalar`, not of `cartpole`"));
    let mut args = vec!["merge", "scalar"];
    args.extend(all.iter().map(String::as_str));
    args.extend(["--config", &config, "--out", &out_dir]);
    let out = flop(&args);
    assert!(
        text(&out.stderr).contains("another scenario"),
        "{}",
        text(&out.stderr)
    );
    assert!(
        !dir.join("merged").exists(),
        "nothing written by a refused merge"
    );
    for bad in ["3/3", "1", "a/b"] {
        let out = flop(&["sweep", "scalar", "--runs", "10", "--shard", bad]);
        assert!(!out.status.success());
        assert!(
            text(&out.stderr).contains("write i/n"),
            "{}",
            text(&out.stderr)
        );
    }
}

/// The study programs share `flop`'s clap interface: `--help` says what each prints
/// and writes, a bad argument is refused with the usage, and `cartpole --runs 0` is
/// refused before any work.
#[test]
fn the_study_programs_say_what_they_do_and_refuse_bad_arguments() {
    for (exe, mentions) in [
        (env!("CARGO_BIN_EXE_scalar"), "docs/models/scalar.md"),
        (env!("CARGO_BIN_EXE_cartpole"), "docs/models/cartpole.md"),
        (env!("CARGO_BIN_EXE_car"), "docs/models/car.md"),
    ] {
        let help = Command::new(exe).arg("--help").output().unwrap();
        assert!(help.status.success());
        let help = text(&help.stdout);
        assert!(
            help.contains(mentions) && help.contains("--out <DIR>"),
            "{help}"
        );
        let bad = Command::new(exe).arg("--bogus").output().unwrap();
        assert_eq!(bad.status.code(), Some(2));
        assert!(
            text(&bad.stderr).contains("Usage:"),
            "{}",
            text(&bad.stderr)
        );
    }
    let none = Command::new(env!("CARGO_BIN_EXE_cartpole"))
        .args(["--runs", "0"])
        .output()
        .unwrap();
    assert_eq!(none.status.code(), Some(2));
    assert!(text(&none.stderr).contains("at least 1"));
}

#[test]
fn run_car_runs_each_study_and_writes_its_plots() {
    let dir = scratch("car");
    let out_dir = dir.join("out");
    let run = |args: &[&str]| {
        let mut all = vec!["run", "car"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["--out", out_dir.to_str().unwrap()]);
        let out = flop(&all);
        assert!(out.status.success(), "{args:?}: {}", text(&out.stderr));
        text(&out.stdout)
    };
    let car = out_dir.join("car/cornering");
    // The default, the 70 m corner.
    let s = run(&[]);
    assert!(s.contains("70 m corner"), "{s}");
    for file in [
        "run.csv",
        "path.svg",
        "speed.svg",
        "steering.svg",
        "torques.svg",
    ] {
        assert!(car.join(file).exists(), "{file}");
    }
    // An obstacle scenario through the estimator: its figures, the penalty terms and
    // the estimate's error.
    let s = run(&["--scenario", "frontal"]);
    let car = out_dir.join("car/frontal");
    assert!(
        s.contains("through the sensors and the EKF (seed 0)") && s.contains("RMS"),
        "{s}"
    );
    assert!(s.lines().any(|l| l.starts_with("no ")), "no contact: {s}");
    assert!(car.join("penalty_terms.svg").exists() && car.join("estimate_error.svg").exists());
    let csv = std::fs::read_to_string(car.join("run.csv")).unwrap();
    assert!(csv.starts_with("t,x_pos,y_pos,psi,u,v,w,w_r,w_f,steer,steer_cmd,c_r,c_f"));
    // The hairpin with its searched plan.
    let s = run(&["--scenario", "hairpin"]);
    let car = out_dir.join("car/hairpin");
    assert!(s.contains("25.030"), "{s}");
    let laps = std::fs::read_to_string(car.join("laps.csv")).unwrap();
    assert!(laps
        .lines()
        .next()
        .unwrap()
        .ends_with(",manoeuvre,distance,offset"));
    assert!(laps.contains(",steer + accelerate,"));
}

#[test]
fn the_car_s_committed_scenario_files_run_and_print_config_round_trips() {
    let dir = scratch("car-files");
    let names = committed_scenarios("car");
    assert!(names.len() >= 4, "{names:?}");
    for file in &names {
        if file.to_str().unwrap().contains("monza") {
            continue; // three laps: the lap test drives ten
        }
        let out = flop(&[
            "run",
            "car",
            "--config",
            file.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}: {}",
            file.display(),
            text(&out.stderr)
        );
    }
    // What --print-config writes reads back as the same scenario.
    for name in ["cornering", "parked", "crossing", "monza"] {
        let printed = flop(&["run", "car", "--scenario", name, "--print-config"]);
        assert!(printed.status.success());
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, &printed.stdout).unwrap();
        let again = flop(&[
            "run",
            "car",
            "--config",
            file.to_str().unwrap(),
            "--print-config",
        ]);
        assert_eq!(text(&again.stdout), text(&printed.stdout), "{name}");
    }
}

#[test]
fn bad_car_files_are_refused_with_the_key_and_write_nothing() {
    let cases: &[(&str, &str, &str)] = &[
        ("unknown", "colour = 1\n", "unknown field `colour`"),
        ("study", "study = \"rally\"\n", "not a study"),
        (
            "foreign",
            "study = \"laps\"\nradius = 50.0\n",
            "not a key of the `laps` study",
        ),
        ("radius", "radius = 1.0\n", "|radius| ≥ 5 m"),
        ("speed", "start_speed = 0.0\n", "1-60 m/s"),
        ("horizon", "horizon = 1e9\n", "at most 3600 s"),
        (
            "parked",
            "study = \"obstacle\"\nscenario = \"corner\"\nother_speed = 3.0\n",
            "parked",
        ),
        (
            "scenario",
            "study = \"obstacle\"\nscenario = \"moose\"\n",
            "unknown obstacle scenario",
        ),
        (
            "laps",
            "study = \"laps\"\ntrack = \"monza\"\nlaps = 0\n",
            "1-100",
        ),
        ("hairpin", "study = \"laps\"\nlaps = 2\n", "driven once"),
        (
            "track",
            "study = \"laps\"\ntrack = \"spa\"\n",
            "not a track",
        ),
        ("type", "seed = -1\n", "seed"),
    ];
    for (name, body, words) in cases {
        let dir = scratch(&format!("car-bad-{name}"));
        let config = dir.join("bad.toml");
        std::fs::write(&config, body).unwrap();
        let out_dir = dir.join("out");
        let out = flop(&[
            "run",
            "car",
            "--config",
            config.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        let err = text(&out.stderr);
        assert!(!out.status.success(), "{name}: accepted");
        assert!(
            err.contains("bad.toml"),
            "{name}: the file is not named: {err}"
        );
        assert!(err.contains(words), "{name}: no `{words}` in: {err}");
        assert!(
            !out_dir.exists(),
            "{name}: output written despite the error"
        );
    }
    // The car's studies are runs, not campaigns.
    let out = flop(&["sweep", "car"]);
    assert!(!out.status.success() && text(&out.stderr).contains("flop run car"));
}

/// `flop run catamaran` flies the §4.4 mission under FLOP and writes its run and plots;
/// `--print-config` round-trips; a file changes the pilot, the weather and a ship;
/// `flop compare` flies both pilots; `flop sweep` tallies a campaign.
#[test]
fn catamaran_runs_compares_and_sweeps() {
    let dir = scratch("catamaran");
    let out_arg = dir.to_str().unwrap();
    let out = flop(&["run", "catamaran", "--out", out_arg]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        stdout.contains(
            "FLOP           target (within 10 m): 181.3 s; clearance to the hulls 32.1 / 17.0 m"
        ),
        "{stdout}"
    );
    for file in [
        "flop.csv",
        "flop_path.svg",
        "flop_speed.svg",
        "flop_commands.svg",
    ] {
        let bytes = std::fs::read(dir.join("catamaran").join(file)).unwrap();
        assert!(bytes.len() > 1000, "{file}");
    }
    let csv = std::fs::read_to_string(dir.join("catamaran/flop.csv")).unwrap();
    assert!(
        csv.starts_with("t,x_pos,y_pos,psi,u,v,r,w1,w2"),
        "{}",
        &csv[..80]
    );

    // --print-config, fed back, changes nothing.
    let printed = flop(&["run", "catamaran", "--scenario", "moving", "--print-config"]);
    let config = dir.join("moving.toml");
    std::fs::write(&config, &printed.stdout).unwrap();
    let again = flop(&[
        "run",
        "catamaran",
        "--config",
        config.to_str().unwrap(),
        "--print-config",
    ]);
    assert_eq!(text(&again.stdout), text(&printed.stdout));

    // A file: the baseline flies, in a wind, round one ship of its own.
    let file = dir.join("mine.toml");
    std::fs::write(
        &file,
        "pilot = \"line-of-sight\"\n[mission]\nwind = [0.0, -10.0]\n[[mission.ships]]\n\
         x = 700.0\ny = 0.0\nheading = 1.5707963267948966\nlength = 60.0\nbeam = 10.0\nspeed = 0.0\n",
    )
    .unwrap();
    let out = flop(&[
        "run",
        "catamaran",
        "--config",
        file.to_str().unwrap(),
        "--out",
        out_arg,
    ]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        stdout.contains("1 ships") && stdout.contains("line of sight"),
        "{stdout}"
    );
    assert!(dir.join("catamaran/line_of_sight_path.svg").exists());

    let out = flop(&[
        "compare",
        "catamaran",
        "--scenario",
        "weather",
        "--out",
        out_arg,
    ]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        stdout.contains("FLOP ") && stdout.contains("line of sight "),
        "{stdout}"
    );
    assert!(dir.join("catamaran/compare_path.svg").exists());

    let out = flop(&["sweep", "catamaran", "--runs", "3", "--out", out_arg]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(stdout.contains("FLOP             100.0 %"), "{stdout}");
    let sweep = std::fs::read_to_string(dir.join("catamaran/sweep.csv")).unwrap();
    assert_eq!(sweep.lines().count(), 4, "{sweep}");
}

/// Bad catamaran scenario files and arguments are refused with what is wrong, naming the
/// file, before anything runs.
#[test]
fn bad_catamaran_scenarios_are_refused() {
    let dir = scratch("catamaran-bad");
    let refused = |body: &str, expected: &str| {
        let file = dir.join("bad.toml");
        std::fs::write(&file, body).unwrap();
        let out = flop(&[
            "run",
            "catamaran",
            "--config",
            file.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
        ]);
        let stderr = text(&out.stderr);
        assert!(!out.status.success());
        assert!(
            stderr.contains("bad.toml") && stderr.contains(expected),
            "{stderr}"
        );
    };
    refused("[mission]\nwnd = [0.0, 1.0]\n", "unknown field `wnd`");
    refused("pilot = \"autopilot\"\n", "unknown variant `autopilot`");
    refused("[mission]\nhorizon = 1e9\n", "horizon must be 0-3600 s");
    refused("[mission]\ncurrent = [0.0, \"a\"]\n", "expected f64");
    refused(
        "[mission]\nwind = [40.0, 0.0]\n",
        "wind must be finite and at most 30 m/s",
    );
    refused("[baseline]\nlookahead = -1.0\n", "lookahead");
    refused("[mission\n", "bad.toml:1");
    assert!(!dir.join("catamaran").join("flop.csv").exists());
    let out = flop(&["run", "catamaran", "--scenario", "stormy"]);
    assert!(text(&out.stderr).contains(
        "unknown catamaran scenario `stormy`; the scenarios are: thesis, moving, position, weather"
    ));
    let out = flop(&["tune", "catamaran"]);
    assert!(text(&out.stderr).contains("not sharded, merged or tuned"));
}

/// The catamaran's committed scenario files (`docs/models/catamaran/scenarios`) run, the
/// craft reaching the target in each, and their `--print-config` round-trips.
#[test]
fn the_catamaran_s_committed_scenario_files_run() {
    let dir = scratch("catamaran-files");
    let names = committed_scenarios("catamaran");
    assert!(names.len() >= 3, "{names:?}");
    for file in &names {
        let path = file.to_str().unwrap();
        let out = flop(&[
            "compare",
            "catamaran",
            "--config",
            path,
            "--out",
            dir.to_str().unwrap(),
        ]);
        let stdout = text(&out.stdout);
        assert!(out.status.success(), "{path}: {}", text(&out.stderr));
        assert!(!stdout.contains("not reached"), "{path}: {stdout}");
        let printed = flop(&["run", "catamaran", "--config", path, "--print-config"]);
        let again = dir.join("again.toml");
        std::fs::write(&again, &printed.stdout).unwrap();
        let twice = flop(&[
            "run",
            "catamaran",
            "--config",
            again.to_str().unwrap(),
            "--print-config",
        ]);
        assert_eq!(text(&twice.stdout), text(&printed.stdout), "{path}");
    }
}

/// `flop expand rocket` prints the rocket's generated plant with its shared rigid-body
/// module, and `flop list` names it.
#[test]
fn the_rocket_is_listed_and_expands() {
    let out = flop(&["expand", "rocket"]);
    let code = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(code.contains("pub mod rigid_body") && code.contains("pub fn atmosphere"));
    assert!(code.contains("pub struct Rocket"));
    let list = text(&flop(&["list"]).stdout);
    assert!(list.contains("rocket") && list.contains("§5") && list.contains("q0, q1, q2, q3"));
}

/// `flop run rocket` flies the landing burn and writes its run and plots; a file changes
/// the wind; `--print-config` round-trips; `flop sweep rocket` tallies a campaign; bad
/// files are refused naming the file.
#[test]
fn rocket_landings_run_and_sweep() {
    let dir = scratch("rocket");
    let out_arg = dir.to_str().unwrap();
    let out = flop(&["run", "rocket", "--out", out_arg]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        stdout.contains("FLOP      touchdown after 16.22 s: 1.46 m/s down, 0.00 m/s across"),
        "{stdout}"
    );
    assert!(stdout.contains("within the limits: yes"), "{stdout}");
    for file in [
        "landing.csv",
        "landing_altitude.svg",
        "landing_speed.svg",
        "landing_throttle.svg",
        "landing_tilt.svg",
    ] {
        let bytes = std::fs::read(dir.join("rocket").join(file)).unwrap();
        assert!(bytes.len() > 1000, "{file}");
    }
    let file = dir.join("gale.toml");
    std::fs::write(&file, "wind = [25.0, 0.0]\n[tuning]\nmax_tilt = 0.1\n").unwrap();
    let out = flop(&[
        "run",
        "rocket",
        "--config",
        file.to_str().unwrap(),
        "--out",
        out_arg,
    ]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(stdout.contains("within the limits: no"), "{stdout}");
    let printed = flop(&["run", "rocket", "--scenario", "wind-70", "--print-config"]);
    let again_file = dir.join("again.toml");
    std::fs::write(&again_file, &printed.stdout).unwrap();
    let again = flop(&[
        "run",
        "rocket",
        "--config",
        again_file.to_str().unwrap(),
        "--print-config",
    ]);
    assert_eq!(text(&again.stdout), text(&printed.stdout));
    let out = flop(&["sweep", "rocket", "--runs", "24"]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        stdout.contains("FLOP      within the limits: 23 (95.8 %)")
            && stdout.contains("baseline  within the limits: 13 (54.2 %)"),
        "{stdout}"
    );
    // The whole descents' campaigns: unaimed 1 on the pad and 23 soft but off it;
    // aimed 23 on the pad and 1 soft but off it.
    assert!(
        stdout.contains(
            "FLOP, entry burn no aim descents within the limits: 1 (4.2 %); soft but off the pad: 23"
        ) && stdout.contains(
            "FLOP, entry burn aimed  descents within the limits: 23 (95.8 %); soft but off the pad: 1"
        ),
        "{stdout}"
    );
    for (body, expected) in [
        ("wnd = [1.0, 0.0]\n", "unknown field `wnd`"),
        ("altitude = 1e9\n", "altitude must be 20 m-30 km"),
        ("[tuning]\ndtau = -1.0\n", "Δτ"),
        ("wind = [0.0, \"a\"]\n", "expected f64"),
    ] {
        std::fs::write(&file, body).unwrap();
        let out = flop(&[
            "run",
            "rocket",
            "--config",
            file.to_str().unwrap(),
            "--out",
            out_arg,
        ]);
        let stderr = text(&out.stderr);
        assert!(
            !out.status.success() && stderr.contains("gale.toml") && stderr.contains(expected),
            "{stderr}"
        );
    }
    let out = flop(&[
        "compare",
        "rocket",
        "--scenario",
        "wind-50",
        "--out",
        out_arg,
    ]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        stdout.contains("FLOP ") && stdout.contains("baseline "),
        "{stdout}"
    );
    assert!(dir.join("rocket/baseline_tilt.svg").exists());
    let out = flop(&["tune", "rocket"]);
    assert!(text(&out.stderr).contains("not sharded, merged or tuned"));
}

/// `flop run rocket --scenario descent` flies the whole descent: each phase's start, the
/// touchdown within the limits, the run with its `phase` column and plots; a file over
/// it changes the mission and `--print-config` round-trips; a bad file is refused
/// naming it; `compare` is refused for the descent.
#[test]
fn the_rocket_s_whole_descent_runs() {
    let dir = scratch("rocket-descent");
    let out_arg = dir.to_str().unwrap();
    let out = flop(&["run", "rocket", "--scenario", "descent", "--out", out_arg]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    for phase in ["flip", "coast", "entry burn", "descent", "landing"] {
        assert!(
            stdout
                .lines()
                .any(|l| l.starts_with(phase) && l.contains(" from ")),
            "{phase}: {stdout}"
        );
    }
    let flop_line = stdout.lines().find(|l| l.starts_with("FLOP ")).unwrap();
    assert!(flop_line.ends_with("within the limits: yes"), "{stdout}");
    let csv = std::fs::read_to_string(dir.join("rocket/descent.csv")).unwrap();
    assert!(csv.lines().next().unwrap().contains("phase"));
    assert!(csv.lines().any(|l| l.contains(",4,") || l.ends_with(",4")));
    for file in [
        "descent_altitude.svg",
        "descent_speed.svg",
        "descent_pitch.svg",
    ] {
        let bytes = std::fs::read(dir.join("rocket").join(file)).unwrap();
        assert!(bytes.len() > 1000, "{file}");
    }
    let printed = flop(&["run", "rocket", "--scenario", "descent", "--print-config"]);
    let config = text(&printed.stdout);
    assert!(config.contains("entry_speed = 800.0"), "{config}");
    let again = dir.join("descent.toml");
    std::fs::write(&again, &printed.stdout).unwrap();
    let path = again.to_str().unwrap();
    let twice = flop(&[
        "run",
        "rocket",
        "--scenario",
        "descent",
        "--config",
        path,
        "--print-config",
    ]);
    assert_eq!(text(&twice.stdout), config);
    let bad = dir.join("steep.toml");
    std::fs::write(
        &bad,
        "entry_angle = 2.0
",
    )
    .unwrap();
    let bad_arg = bad.to_str().unwrap();
    let out = flop(&[
        "run",
        "rocket",
        "--scenario",
        "descent",
        "--config",
        bad_arg,
    ]);
    assert!(!out.status.success());
    assert!(
        text(&out.stderr).contains("steep.toml"),
        "{}",
        text(&out.stderr)
    );
    let out = flop(&["compare", "rocket", "--scenario", "descent"]);
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains("the whole descent is run"));
}

/// The rocket's committed scenario files (`docs/models/rocket/scenarios`) run with
/// `compare`: FLOP lands within the limits in each (the baseline does not in the heavy
/// stage's crosswind: 3.5 m/s down), and their `--print-config` round-trips.
#[test]
fn the_rocket_s_committed_scenario_files_run() {
    let dir = scratch("rocket-files");
    let names = committed_scenarios("rocket");
    assert!(names.len() >= 3, "{names:?}");
    for file in &names {
        let path = file.to_str().unwrap();
        let out = flop(&[
            "compare",
            "rocket",
            "--config",
            path,
            "--out",
            dir.to_str().unwrap(),
        ]);
        let stdout = text(&out.stdout);
        assert!(out.status.success(), "{path}: {}", text(&out.stderr));
        let flop_line = stdout.lines().find(|l| l.starts_with("FLOP ")).unwrap();
        assert!(
            flop_line.ends_with("within the limits: yes"),
            "{path}: {stdout}"
        );
        let printed = flop(&["run", "rocket", "--config", path, "--print-config"]);
        let again = dir.join("again.toml");
        std::fs::write(&again, &printed.stdout).unwrap();
        let twice = flop(&[
            "run",
            "rocket",
            "--config",
            again.to_str().unwrap(),
            "--print-config",
        ]);
        assert_eq!(text(&twice.stdout), text(&printed.stdout), "{path}");
    }
}

/// `flop run microrobot` flies the waypoints and writes its run and plots; `compare`
/// flies both robots; a file changes the route; `--print-config` round-trips; bad files
/// are refused naming the file; `sweep` is refused.
#[test]
fn micro_robot_runs_and_compares() {
    let dir = scratch("microrobot");
    let out_arg = dir.to_str().unwrap();
    let out = flop(&["run", "microrobot", "--out", out_arg]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        stdout.contains(
            "SFNU  waypoints passed within 0.84 mm (worst), the last reached after 4.1 s"
        ),
        "{stdout}"
    );
    for file in [
        "run.csv",
        "run_top.svg",
        "run_side.svg",
        "run_attitude.svg",
        "run_force.svg",
    ] {
        let bytes = std::fs::read(dir.join("microrobot").join(file)).unwrap();
        assert!(bytes.len() > 1000, "{file}");
    }
    let out = flop(&[
        "compare",
        "microrobot",
        "--scenario",
        "vertical",
        "--out",
        out_arg,
    ]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        stdout.contains("SFNU  vertical path: RMS error 0.86 mm")
            && stdout.contains("SSND  vertical path: RMS error 1.04 mm"),
        "{stdout}"
    );
    assert!(dir.join("microrobot/ssnd_force.svg").exists());
    let printed = flop(&["run", "microrobot", "--scenario", "3-d", "--print-config"]);
    let again_file = dir.join("again.toml");
    std::fs::write(&again_file, &printed.stdout).unwrap();
    let again = flop(&[
        "run",
        "microrobot",
        "--config",
        again_file.to_str().unwrap(),
        "--print-config",
    ]);
    assert_eq!(text(&again.stdout), text(&printed.stdout));
    let file = dir.join("pool.toml");
    for (body, expected) in [
        ("rout = \"linear\"\n", "unknown field `rout`"),
        ("route = \"loop\"\n", "unknown variant `loop`"),
        ("horizon = 1e9\n", "the horizon 1000000000 s"),
        ("radius = nan\n", "the waypoints' radius NaN mm"),
        ("[noise]\nposition = -1.0\n", "the camera noise"),
        ("[tuning]\nforce = 0.0\n", "the micro-robot's tuning"),
        ("design = \"sfnv\"\n", "unknown variant `sfnv`"),
    ] {
        std::fs::write(&file, body).unwrap();
        let out = flop(&[
            "run",
            "microrobot",
            "--config",
            file.to_str().unwrap(),
            "--out",
            out_arg,
        ]);
        let stderr = text(&out.stderr);
        assert!(
            !out.status.success() && stderr.contains("pool.toml") && stderr.contains(expected),
            "{body}: {stderr}"
        );
    }
    let out = flop(&["sweep", "microrobot"]);
    assert!(text(&out.stderr).contains("not swept, sharded, merged or tuned"));
    let out = flop(&["run", "microrobot", "--scenario", "spiral"]);
    assert!(text(&out.stderr).contains("unknown microrobot scenario `spiral`"));
}

/// The micro-robot's committed scenario files (`docs/models/microrobot/scenarios`) run
/// with `compare` (both robots) and round-trip through `--print-config`.
#[test]
fn the_micro_robot_s_committed_scenario_files_run() {
    let dir = scratch("microrobot-files");
    let names = committed_scenarios("microrobot");
    assert!(names.len() >= 3, "{names:?}");
    for file in &names {
        let path = file.to_str().unwrap();
        let out = flop(&[
            "compare",
            "microrobot",
            "--config",
            path,
            "--out",
            dir.to_str().unwrap(),
        ]);
        let stdout = text(&out.stdout);
        assert!(out.status.success(), "{path}: {}", text(&out.stderr));
        assert!(
            stdout.contains("SFNU ") && stdout.contains("SSND "),
            "{stdout}"
        );
        let printed = flop(&["run", "microrobot", "--config", path, "--print-config"]);
        let again = dir.join("again.toml");
        std::fs::write(&again, &printed.stdout).unwrap();
        let twice = flop(&[
            "run",
            "microrobot",
            "--config",
            again.to_str().unwrap(),
            "--print-config",
        ]);
        assert_eq!(text(&twice.stdout), text(&printed.stdout), "{path}");
    }
}
