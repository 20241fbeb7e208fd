//! The `flop` command line as a user meets it: every verb of every scenario of every
//! study (read from the registry, so that a new study is walked too), the one scenario
//! dialect's errors at file:line:column with the key, campaigns sharded and merged bit
//! for bit, a run replayed from its campaign, options out of range, shards that cannot
//! be trusted, and what happens to the files when something fails.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use flop_studies::AnyStudy;

fn flop(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flop"))
        .args(args)
        .output()
        .expect("flop runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A fresh directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("flop-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The files a directory holds, sorted (hidden temporary files included).
fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

fn study(name: &str) -> &'static dyn AnyStudy {
    *models::studies::all()
        .iter()
        .find(|s| s.about().name == name)
        .unwrap_or_else(|| panic!("no study {name}"))
}

/// Runs `flop` and asserts success, returning stdout.
fn ok(args: &[&str]) -> String {
    let out = flop(args);
    assert!(
        out.status.success(),
        "flop {}: {}{}",
        args.join(" "),
        text(&out.stdout),
        text(&out.stderr)
    );
    assert!(
        !text(&out.stderr).contains("panicked"),
        "{}",
        text(&out.stderr)
    );
    text(&out.stdout)
}

/// Runs `flop` and asserts a failure with exit code 1 and no panic, returning stderr.
fn refused(args: &[&str]) -> String {
    let out = flop(args);
    let err = text(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(1),
        "flop {}: {}{err}",
        args.join(" "),
        text(&out.stdout)
    );
    assert!(!err.contains("panicked"), "{err}");
    err
}

/// What each scenario of each study offers beyond `run`: (compare, sweep, tune). The
/// table of the studies issue, every verb either offered or refused with a reason;
/// `every_scenario_offers_what_the_table_says` checks the registry against it.
const OFFERS: &[(&str, &str, [bool; 3])] = &[
    ("scalar", "default", [true, true, true]),
    ("cartpole", "hanging", [true, true, true]),
    ("cartpole", "horizontal", [true, true, true]),
    ("cartpole", "perturbed", [true, true, true]),
    ("cartpole", "impulse", [true, true, true]),
    ("car", "cornering", [true, true, false]),
    ("car", "track", [false, false, false]),
    ("car", "cruise", [true, false, false]),
    ("car", "parked", [false, true, false]),
    ("car", "frontal", [false, true, false]),
    ("car", "rear-end", [false, true, false]),
    ("car", "crossing", [false, true, false]),
    ("car", "hairpin", [false, false, false]),
    ("car", "monza", [false, false, false]),
    ("catamaran", "thesis", [true, true, true]),
    ("catamaran", "moving", [true, true, true]),
    ("catamaran", "position", [true, true, true]),
    ("catamaran", "weather", [true, true, true]),
    ("rocket", "calm", [true, true, true]),
    ("rocket", "wind-50", [true, true, true]),
    ("rocket", "wind-70", [true, true, true]),
    ("rocket", "wind-90", [true, true, true]),
    ("rocket", "tilted", [true, true, true]),
    ("rocket", "descent", [false, true, true]),
    ("rocket", "descent-wind-50", [false, true, true]),
    ("microrobot", "waypoints", [true, true, true]),
    ("microrobot", "waypoints-2", [true, true, true]),
    ("microrobot", "linear", [true, true, true]),
    ("microrobot", "horizontal", [true, true, true]),
    ("microrobot", "vertical", [true, true, true]),
    ("microrobot", "3-d", [true, true, true]),
    ("microrobot", "designs", [true, false, true]),
];

#[test]
fn every_scenario_offers_what_the_table_says() {
    let mut listed = Vec::new();
    for s in models::studies::all() {
        for c in s.about().scenarios {
            let offers = s.offers(c.name).unwrap();
            let got = [
                offers.compare.is_ok(),
                offers.sweep.is_ok(),
                offers.tune.is_ok(),
            ];
            let want = OFFERS
                .iter()
                .find(|(m, n, _)| *m == s.about().name && *n == c.name)
                .unwrap_or_else(|| panic!("{} {} is not in the table", s.about().name, c.name));
            assert_eq!(got, want.2, "{} {}: {offers:?}", s.about().name, c.name);
            // A refusal says why, in words.
            for reason in [
                &offers.compare.err(),
                &offers.sweep.err(),
                &offers.tune.err(),
            ]
            .into_iter()
            .flatten()
            {
                assert!(reason.len() > 30, "{} {}: {reason}", s.about().name, c.name);
            }
            listed.push((s.about().name, c.name));
        }
    }
    assert_eq!(
        listed.len(),
        OFFERS.len(),
        "a scenario of the table is gone"
    );
}

#[test]
fn list_shows_every_study_its_plants_and_what_each_scenario_offers() {
    let s = ok(&["list"]);
    for study in models::studies::all() {
        let about = study.about();
        assert!(
            s.contains(&format!("{} ({}", about.name, about.title)),
            "{s}"
        );
        for p in about.plants {
            assert!(s.contains(&format!("plant {}: states {}", p.name, p.states.join(", "))));
        }
        for c in about.scenarios {
            assert!(s.contains(c.name) && s.contains(c.about), "{}: {s}", c.name);
        }
    }
    assert!(s.contains("    monza      [run] laps"), "{s}");
    assert!(s.contains("    default  [run compare sweep tune]"), "{s}");
}

/// Every verb of every scenario of `name`'s study, on its quick case (the scenario's
/// `quick` lines merged over it): `run` writes its CSV, `--print-config` round-trips
/// through `--config`, an unknown key is refused at its line and column, `compare`,
/// `sweep` and `tune` run or are refused with the reason the study gives, and a
/// two-way shard of the sweep merges into the sweep's files byte for byte.
fn walk(name: &str) {
    let s = study(name);
    for c in s.about().scenarios {
        let dir = scratch(&format!("walk-{name}-{}", c.name));
        let quick = s.quick(c.name).unwrap();
        let config = dir.join("quick.toml");
        std::fs::write(&config, format!("scenario = \"{}\"\n{quick}", c.name)).unwrap();
        let cfg = config.to_str().unwrap();
        let out = dir.join("out");
        let o = out.to_str().unwrap();
        let results = out.join(name).join(c.name);
        let what = format!("{name} {}", c.name);

        // --print-config round-trips through --config.
        let printed = ok(&["run", name, "--config", cfg, "--print-config"]);
        assert!(printed.starts_with(&format!("scenario = \"{}\"\n", c.name)));
        let again = dir.join("printed.toml");
        std::fs::write(&again, &printed).unwrap();
        let reprinted = ok(&[
            "run",
            name,
            "--config",
            again.to_str().unwrap(),
            "--print-config",
        ]);
        assert_eq!(printed, reprinted, "{what}");
        assert!(!out.exists(), "{what}: --print-config wrote files");

        // An unknown key, refused at file:line:column with the key.
        let bogus = dir.join("bogus.toml");
        std::fs::write(&bogus, format!("{printed}bogus_key = 1\n")).unwrap();
        let err = refused(&["run", name, "--config", bogus.to_str().unwrap()]);
        let at = format!(
            "{}:{}:1: key `bogus_key`",
            bogus.display(),
            printed.lines().count() + 1
        );
        // (A key after a table header belongs to that table: its path says so.)
        assert!(
            err.contains(&at) || err.contains(".bogus_key`"),
            "{what}: no `{at}` in {err}"
        );

        // run
        ok(&["run", name, "--config", cfg, "--out", o]);
        assert!(
            files_in(&results)
                .iter()
                .any(|f| f.ends_with(".csv") && !f.starts_with('.')),
            "{what}: run wrote {:?}",
            files_in(&results)
        );
        let offers = s.offers(c.name).unwrap();

        // compare
        match &offers.compare {
            Ok(_) => {
                ok(&["compare", name, "--config", cfg, "--out", o]);
            }
            Err(reason) => {
                let err = refused(&["compare", name, "--config", cfg, "--out", o]);
                assert!(err.contains(reason.as_str()), "{what}: {err}");
            }
        }

        // sweep, its shards and their merge
        match &offers.sweep {
            Ok(()) => {
                let sweep = |extra: &[&str], out: &str| {
                    let mut a = vec!["sweep", name, "--config", cfg, "--runs", "2", "--seed", "5"];
                    a.extend(extra);
                    a.extend(["--out", out]);
                    ok(&a)
                };
                let whole = sweep(&[], o);
                assert!(whole.contains("succeeded: "), "{what}: {whole}");
                let csv = std::fs::read(results.join("sweep.csv")).unwrap();
                let shards = dir.join("shards");
                let sh = shards.to_str().unwrap();
                sweep(&["--shard", "0/2"], sh);
                sweep(&["--shard", "1/2"], sh);
                let shard_dir = shards.join(name).join(c.name);
                let merged = dir.join("merged");
                let merged_out = ok(&[
                    "merge",
                    name,
                    "--config",
                    cfg,
                    shard_dir.join("sweep_shard_1_of_2.csv").to_str().unwrap(),
                    shard_dir.join("sweep_shard_0_of_2.csv").to_str().unwrap(),
                    "--out",
                    merged.to_str().unwrap(),
                ]);
                let merged_csv =
                    std::fs::read(merged.join(name).join(c.name).join("sweep.csv")).unwrap();
                assert_eq!(csv, merged_csv, "{what}: the merge differs from the sweep");
                // The printed figures are the same too, but for where they were written.
                let figures = |s: &str| {
                    s.lines()
                        .filter(|l| !l.starts_with("wrote "))
                        .collect::<Vec<_>>()
                        .join("\n")
                };
                assert_eq!(figures(&whole), figures(&merged_out), "{what}");
            }
            Err(reason) => {
                let err = refused(&["sweep", name, "--config", cfg, "--runs", "2", "--out", o]);
                assert!(err.contains(reason.as_str()), "{what}: {err}");
            }
        }

        // tune
        match &offers.tune {
            Ok(()) => {
                let out = flop(&[
                    "tune",
                    name,
                    "--config",
                    cfg,
                    "--iterations",
                    "1",
                    "--out",
                    o,
                ]);
                let err = text(&out.stderr);
                assert!(!err.contains("panicked"), "{what}: {err}");
                // A quick case may fail the study's requirement in every run: then the
                // refusal says so and nothing is written.
                if out.status.success() {
                    let tuned = results.join("tuned.toml");
                    ok(&[
                        "run",
                        name,
                        "--config",
                        tuned.to_str().unwrap(),
                        "--print-config",
                    ]);
                } else {
                    assert!(err.contains("every one of the"), "{what}: {err}");
                }
            }
            Err(reason) => {
                let err = refused(&[
                    "tune",
                    name,
                    "--config",
                    cfg,
                    "--iterations",
                    "1",
                    "--out",
                    o,
                ]);
                assert!(err.contains(reason.as_str()), "{what}: {err}");
            }
        }
    }
}

#[test]
fn every_verb_of_the_scalar_plant() {
    walk("scalar");
}

#[test]
fn every_verb_of_the_cartpole() {
    walk("cartpole");
}

#[test]
fn every_verb_of_the_car() {
    walk("car");
}

#[test]
fn every_verb_of_the_catamaran() {
    walk("catamaran");
}

#[test]
fn every_verb_of_the_rocket() {
    walk("rocket");
}

#[test]
fn every_verb_of_the_microrobot() {
    walk("microrobot");
}

/// Writes `body` as a scenario file and runs `flop run MODEL --config` with it,
/// asserting a refusal that names `at` (`LINE:COLUMN: key `KEY``) and `says`, with
/// nothing written.
fn bad_file(model: &str, body: &str, at: &str, says: &str) {
    let dir = scratch(&format!("bad-{model}-{}", body.len()));
    let config = dir.join("bad.toml");
    std::fs::write(&config, body).unwrap();
    let out_dir = dir.join("out");
    let err = refused(&[
        "run",
        model,
        "--config",
        config.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let place = format!("{}:{at}", config.display());
    assert!(err.contains(&place), "{body}: no `{place}` in {err}");
    assert!(err.contains(says), "{body}: no `{says}` in {err}");
    assert!(!out_dir.exists(), "{body}: wrote files");
}

#[test]
fn bad_files_are_refused_at_their_line_column_and_key_and_write_nothing() {
    // An unknown key, at the top and in a table.
    bad_file(
        "scalar",
        "horizon = 1.0\nbogus = 1\n",
        "2:1: key `bogus`",
        "the keys of the scenario are",
    );
    bad_file(
        "rocket",
        "[landing]\nwind = [1.0, 2.0]\ngust = 3.0\n",
        "3:1: key `landing.gust`",
        "is not a key of `[landing]`",
    );
    // Wrong types, with what was expected.
    bad_file(
        "scalar",
        "horizon = \"long\"\n",
        "1:11: key `horizon`",
        "expected a number",
    );
    bad_file(
        "cartpole",
        "initial_state = [0.0, 1.0, 2.0, \"a\"]\n",
        "1:33: key `initial_state[3]`",
        "expected a number",
    );
    // Out of range, with the range.
    bad_file(
        "cartpole",
        "horizon = -1.0\n",
        "1:11: key `horizon`",
        "must be above 0 and at most 86400",
    );
    bad_file(
        "catamaran",
        "[mission]\nwind = [0.0, 45.0]\n",
        "2:14: key `mission.wind[1]`",
        "at most 30",
    );
    bad_file("scalar", "q = 1e308\n", "1:5: key `q`", "at most 1e12");
    // Not finite.
    bad_file(
        "scalar",
        "dtau = nan\n",
        "1:8: key `dtau`",
        "must be a finite number",
    );
    bad_file(
        "rocket",
        "[landing]\ntilt = inf\n",
        "2:8: key `landing.tilt`",
        "finite",
    );
    // An unknown choice, with the choices.
    bad_file(
        "cartpole",
        "pendulum = \"rodd\"\n",
        "1:12: key `pendulum`",
        "point_mass, rod",
    );
    bad_file(
        "catamaran",
        "pilot = \"autopilot\"\n",
        "1:9: key `pilot`",
        "line-of-sight",
    );
    bad_file(
        "car",
        "scenario = \"parked\"\nsaturation = \"squash\"\n",
        "2:14: key `saturation`",
        "`clamp`, `scale`, `scale-apart`",
    );
    // An unknown base scenario, and a base that --scenario contradicts.
    bad_file(
        "rocket",
        "scenario = \"orbit\"\n",
        "1:12: key `scenario`",
        "calm, wind-50",
    );
    // A tuple of the wrong length.
    bad_file(
        "rocket",
        "[landing]\nwind = [1.0]\n",
        "2:8: key `landing.wind`",
        "",
    );
    // A replaced array's element is whole: its missing key named.
    bad_file(
        "catamaran",
        "[[mission.ships]]\nx = 1.0\n",
        "1:1: key `mission.ships[0]`",
        "missing field `y`",
    );
    // Settings that depend on each other.
    bad_file(
        "scalar",
        "step = 0.5\nhorizon = 0.25\n",
        "1:8: key `step`",
        "longer than the horizon",
    );
    bad_file(
        "cartpole",
        "step = 0.003\ncontrol_period = 0.01\n",
        "2:18: key `control_period`",
        "whole multiple",
    );
    bad_file(
        "scalar",
        "u_min = 3.0\nu_max = 2.0\n",
        "1:9: key `u_min`",
        "is above u_max",
    );
    bad_file(
        "cartpole",
        "[params]\nm_cart = -1.0\n",
        "2:10: key `params.m_cart`",
        "must be > 0",
    );
    bad_file(
        "car",
        "scenario = \"hairpin\"\nlaps = 2\n",
        "2:8: key `laps`",
        "driven once",
    );
    bad_file(
        "car",
        "scenario = \"parked\"\n[other]\nspeed = 3.0\n",
        "3:9: key `other.speed`",
        "parked",
    );
    // A syntax error: an array left open is reported where it opens.
    bad_file(
        "cartpole",
        "q = [1.0\nhorizon = 5.0\n",
        "1:5: key `q`",
        "not closed",
    );
    // The file and --scenario disagree.
    let dir = scratch("two-bases");
    let config = dir.join("impulse.toml");
    std::fs::write(&config, "scenario = \"impulse\"\n").unwrap();
    let err = refused(&[
        "run",
        "cartpole",
        "--scenario",
        "hanging",
        "--config",
        config.to_str().unwrap(),
    ]);
    assert!(err.contains("give one of them"), "{err}");
}

#[test]
fn options_out_of_range_are_refused_before_anything_runs() {
    let dir = scratch("options");
    let o = dir.to_str().unwrap();
    for (args, says) in [
        (&["sweep", "scalar", "--runs", "0"][..], "`--runs`: 0"),
        (
            &["sweep", "scalar", "--runs", "18446744073709551615"][..],
            "a campaign has 1 to 10000000 runs",
        ),
        (
            &["sweep", "scalar", "--runs", "3", "--shard", "3/4"][..],
            "at most as many shares as runs",
        ),
        (
            &["tune", "scalar", "--iterations", "0"][..],
            "`--iterations`: 0",
        ),
        (&["run", "scalar", "--run", "10000000"][..], "`--run`"),
        (
            &["run", "nothing"][..],
            "unknown model `nothing`; the models are: scalar",
        ),
        (
            &["run", "cartpole", "--scenario", "upside-down"][..],
            "unknown cartpole scenario `upside-down`; the scenarios are: hanging",
        ),
        (
            &["compare", "car", "--scenario", "parked"][..],
            "LQR, the car's baseline, has no way to take the obstacle's penalty",
        ),
    ] {
        let mut a = args.to_vec();
        a.extend(["--out", o]);
        let err = refused(&a);
        assert!(err.contains(says), "{args:?}: {err}");
    }
    assert!(files_in(&dir).is_empty(), "{:?}", files_in(&dir));
    // What clap refuses (not a number, a shard that is no share) exits with 2.
    for args in [
        &["sweep", "scalar", "--runs", "1e10"][..],
        &["sweep", "scalar", "--shard", "0/18446744073709551615"][..],
        &["sweep", "scalar", "--shard", "4/4"][..],
    ] {
        let out = flop(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(!text(&out.stderr).contains("panicked"));
    }
}

/// A scalar campaign of `runs` runs seeded `seed`, split in `shares` shard files under
/// `dir`: their paths.
fn scalar_shards(dir: &Path, runs: &str, seed: &str, shares: u64) -> Vec<PathBuf> {
    (0..shares)
        .map(|i| {
            ok(&[
                "sweep",
                "scalar",
                "--runs",
                runs,
                "--seed",
                seed,
                "--shard",
                &format!("{i}/{shares}"),
                "--out",
                dir.to_str().unwrap(),
            ]);
            dir.join(format!("scalar/default/sweep_shard_{i}_of_{shares}.csv"))
        })
        .collect()
}

fn merge(files: &[&Path], extra: &[&str], out: &Path) -> Output {
    let mut a: Vec<&str> = vec!["merge", "scalar"];
    a.extend(files.iter().map(|f| f.to_str().unwrap()));
    a.extend(extra);
    a.extend(["--out", out.to_str().unwrap()]);
    flop(&a)
}

#[test]
fn merge_trusts_no_shard_file() {
    let dir = scratch("merge");
    let files = scalar_shards(&dir.join("shards"), "6", "2", 3);
    let out = dir.join("out");
    let good: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    assert!(merge(&good, &[], &out).status.success());
    let refuse = |files: &[&Path], extra: &[&str], says: &str| {
        let o = merge(files, extra, &dir.join("refused"));
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{says}: {err}");
        assert!(err.contains(says), "{says}: {err}");
        assert!(!dir.join("refused").exists(), "{says}: wrote files");
    };
    refuse(&good[..2], &[], "missing shards: 2/3");
    refuse(&[good[0], good[1], good[1]], &[], "both are shard 1/3");
    let other = scalar_shards(&dir.join("other"), "6", "3", 3);
    refuse(&[good[0], good[1], &other[2]], &[], "their `seed` differs");
    let config = dir.join("other.toml");
    std::fs::write(&config, "horizon = 4.0\n").unwrap();
    refuse(
        &good,
        &["--config", config.to_str().unwrap()],
        "other settings",
    );
    // Edited rows and headers, each refused with its file and line.
    let edited = dir.join("edited.csv");
    let lines: Vec<String> = std::fs::read_to_string(&files[0])
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    let row: Vec<&str> = lines[8].split(',').collect();
    let with = |line: usize, new: String| {
        let mut l = lines.clone();
        l[line] = new;
        std::fs::write(&edited, l.join("\n") + "\n").unwrap();
    };
    let place = |line: usize| format!("{}:{line}", edited.display());
    for (value, says) in [
        (
            format!("{},{},maybe,{}", row[0], row[1], row[3..].join(",")),
            "`success` is `maybe`",
        ),
        (
            format!(
                "{},{},{},{},NaN,{}",
                row[0],
                row[1],
                row[2],
                row[3],
                row[5..].join(",")
            ),
            "`J` is `NaN`",
        ),
        (
            format!(
                "{},{},{},{},inf,{}",
                row[0],
                row[1],
                row[2],
                row[3],
                row[5..].join(",")
            ),
            "`J` is `inf`",
        ),
    ] {
        with(8, value);
        refuse(
            &[&edited, good[1], good[2]],
            &[],
            &format!("{}: {says}", place(9)),
        );
    }
    with(4, "# runs = 0".into());
    refuse(&[&edited, good[1], good[2]], &[], "a campaign has 1 to");
    // A draw that is not this build's (an x0 edited into the shard, say).
    with(
        8,
        format!("{},0000000000000000,{}", row[0], row[2..].join(",")),
    );
    refuse(&[&edited, good[1], good[2]], &[], "drawn scenario differs");
    // Not a shard at all.
    std::fs::write(&edited, "index,J\n0,1.0\n").unwrap();
    refuse(&[&edited], &[], "not a shard file");
}

#[test]
fn a_campaign_run_is_replayed_alone_with_its_files() {
    let dir = scratch("replay");
    let o = dir.to_str().unwrap();
    let s = ok(&["sweep", "scalar", "--runs", "5", "--seed", "3", "--out", o]);
    assert!(
        s.contains("flop run scalar --scenario default --run ") && s.contains(" --seed 3"),
        "{s}"
    );
    let csv = std::fs::read_to_string(dir.join("scalar/default/sweep.csv")).unwrap();
    let row: Vec<&str> = csv.lines().nth(3).unwrap().split(',').collect();
    assert_eq!(row[0], "2");
    let j: f64 = row[4].parse().unwrap();
    let replay = ok(&["run", "scalar", "--run", "2", "--seed", "3", "--out", o]);
    assert!(
        replay.contains("run 2 of the scalar campaign of `default` seeded 3"),
        "{replay}"
    );
    assert!(
        replay.contains(&format!("{j:.5}")),
        "J {j:.5} not in {replay}"
    );
    assert!(dir.join("scalar/default/run.csv").exists());
    // The controller's step time is said beside the results, as a solver's time is.
    assert!(
        replay.contains("run.csv: controller step median ")
            && replay.contains("99th percentile")
            && replay.contains(" steps"),
        "{replay}"
    );
    // The drawn scenario's settings are what --print-config shows of the replay.
    let printed = ok(&[
        "run",
        "scalar",
        "--run",
        "2",
        "--seed",
        "3",
        "--print-config",
    ]);
    assert!(!printed.contains("initial_state = -1.0"), "{printed}");
}

#[test]
fn campaign_figures_say_whether_their_seeds_are_held_out() {
    let dir = scratch("held-out");
    let config = dir.join("quick.toml");
    std::fs::write(&config, "horizon = 0.5\n").unwrap();
    let sweep = |seed: &str, runs: &str| {
        ok(&[
            "sweep",
            "cartpole",
            "--config",
            config.to_str().unwrap(),
            "--runs",
            runs,
            "--seed",
            seed,
            "--out",
            dir.to_str().unwrap(),
        ])
    };
    assert!(sweep("0", "2").contains("seeds: NOT held out"));
    assert!(sweep("1", "2").contains("seeds: held out"));
    let s = ok(&[
        "sweep",
        "scalar",
        "--runs",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        s.contains("no constant of the study was chosen on a campaign"),
        "{s}"
    );
    assert!(s.contains("(95 % interval"), "{s}");
}

#[test]
fn tune_lowers_the_score_and_writes_a_scenario_that_runs() {
    let dir = scratch("tune");
    let o = dir.to_str().unwrap();
    let s = ok(&["tune", "scalar", "--iterations", "20", "--out", o]);
    let score = |label: &str| -> Vec<f64> {
        s.lines()
            .find(|l| l.starts_with(label))
            .unwrap()
            .split_whitespace()
            .skip(1)
            .map(|v| v.parse().unwrap())
            .collect()
    };
    let (dtau, j) = (score("dtau"), score("score"));
    assert!(j[1] <= j[0] && dtau[1] != dtau[0], "{s}");
    let tuned = dir.join("scalar/default/tuned.toml");
    let printed = ok(&[
        "run",
        "scalar",
        "--config",
        tuned.to_str().unwrap(),
        "--print-config",
    ]);
    assert!(
        printed.contains(&format!("dtau = {}", dtau[1])),
        "{printed}"
    );
    ok(&[
        "run",
        "scalar",
        "--config",
        tuned.to_str().unwrap(),
        "--out",
        o,
    ]);
}

#[test]
fn a_tune_whose_every_run_fails_is_an_error_and_writes_no_tuned_toml() {
    let dir = scratch("tune-failed");
    // 10 ms: the scalar plant settles in no Δτ.
    let config = dir.join("short.toml");
    std::fs::write(&config, "horizon = 0.01\n").unwrap();
    let err = refused(&[
        "tune",
        "scalar",
        "--config",
        config.to_str().unwrap(),
        "--iterations",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        err.contains("closed-loop runs failed") && err.contains("no tuned.toml"),
        "{err}"
    );
    assert_eq!(files_in(&dir.join("scalar/default")), Vec::<String>::new());
}

/// `flop run … | head -0`: printing into a closed pipe ends the printing, not the run:
/// every file is written and `flop` ends with success.
#[test]
fn a_closed_stdout_ends_the_printing_but_not_the_files() {
    use std::process::Stdio;
    for (command, files) in [
        ("run", &["run.csv", "run_x.svg", "run_u.svg"][..]),
        (
            "compare",
            &["compare_flop.csv", "compare_lqr.csv", "compare_x.svg"][..],
        ),
        ("sweep", &["sweep.csv", "sweep_J.svg"][..]),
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
            assert!(
                dir.join("scalar/default").join(f).exists(),
                "{command}: no {f}"
            );
        }
    }
}

/// An error printed to a full stderr is lost, but the program still ends with its
/// failure code, not a panic's 101 (issue 37, item 8: `eprintln!` panics there).
#[cfg(target_os = "linux")]
#[test]
fn a_full_stderr_still_ends_in_the_failure_code() {
    use std::process::Stdio;
    let full = || std::fs::OpenOptions::new().write(true).open("/dev/full");
    if full().is_err() {
        return; // no /dev/full in this container: nothing to test against
    }
    for (program, args) in [
        (env!("CARGO_BIN_EXE_flop"), &["run", "no-such-model"][..]),
        (
            env!("CARGO_BIN_EXE_flop"),
            &["sweep", "scalar", "--runs", "0"][..],
        ),
        (env!("CARGO_BIN_EXE_car"), &["--no-such-option"][..]),
    ] {
        let out = Command::new(program)
            .args(args)
            .stdout(Stdio::null())
            .stderr(full().unwrap())
            .output()
            .expect("it runs");
        assert!(
            matches!(out.status.code(), Some(1) | Some(2)),
            "{program} {args:?}: {:?}",
            out.status
        );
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
        let out = flop(&a);
        assert_eq!(out.status.code(), Some(1), "{args:?}: accepted");
        let err = text(&out.stderr);
        assert!(
            err.contains("cannot create the output directory") && err.contains("--out"),
            "{args:?}: {err}"
        );
        // Found before the run: nothing was simulated, nothing printed.
        assert_eq!(text(&out.stdout), "", "{args:?}");
    }
}

#[test]
fn a_failed_plot_leaves_none_of_the_runs_files() {
    let dir = scratch("failed-plot");
    // A directory where run_u.svg goes: that file cannot be put in place.
    std::fs::create_dir_all(dir.join("scalar/default/run_u.svg/in-the-way")).unwrap();
    let err = refused(&["run", "scalar", "--out", dir.to_str().unwrap()]);
    assert!(err.contains("run_u.svg"), "{err}");
    // Neither the CSV nor the other plot, nor a temporary file.
    assert_eq!(files_in(&dir.join("scalar/default")), ["run_u.svg"]);
}

#[test]
fn huge_and_tiny_numbers_are_printed_compactly() {
    let dir = scratch("huge");
    let config = dir.join("huge.toml");
    std::fs::write(&config, "dtau = 1e9\nr = 1e-10\n").unwrap();
    let s = ok(&[
        "run",
        "scalar",
        "--config",
        config.to_str().unwrap(),
        "--print-config",
    ]);
    assert!(
        s.contains("dtau = 1e9\n") && s.contains("r = 1e-10\n"),
        "{s}"
    );
    let longest = s.lines().map(|l| l.chars().count()).max().unwrap_or(0);
    assert!(longest < 100, "a line of {longest} characters: {s}");
}

/// A clearance never measured (the craft starts within its arrival radius) is said to
/// be so, not printed as an infinite result (issue 37, item 8).
#[test]
fn an_unmeasured_clearance_is_not_printed_as_a_result() {
    let dir = scratch("unmeasured");
    let config = dir.join("near.toml");
    std::fs::write(
        &config,
        "scenario = \"thesis\"\n[mission]\narrival_radius = 10000.0\n",
    )
    .unwrap();
    let out = dir.join("out");
    let s = ok(&[
        "run",
        "catamaran",
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(s.contains("clearance to the hulls not measured"), "{s}");
    assert!(!s.contains("inf"), "{s}");
}

#[test]
fn expand_prints_a_models_plant_any_plant_by_name_and_a_users_file() {
    let s = ok(&["expand", "cartpole"]);
    assert!(s.contains("for CartPole") && s.contains("fn fused("), "{s}");
    // A plant's name, whatever its study: the car's cruise model.
    let s = ok(&["expand", "cruise"]);
    assert!(s.contains("for Cruise"), "{s}");
    let err = refused(&["expand", "nothing"]);
    assert!(err.contains("the plants: ScalarTanh, CartPole"), "{err}");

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
    let s = ok(&["expand", "--file", path]);
    assert!(
        s.contains("impl ::flop_runtime::Plant<1, 1> for Mine"),
        "{s}"
    );
    assert!(
        s.contains("impl ::flop_runtime::Plant<1, 1> for Other"),
        "{s}"
    );
    // One plant by name; an unknown name lists the plants.
    assert!(!ok(&["expand", "--file", path, "Other"]).contains("for Mine"));
    assert!(refused(&["expand", "--file", path, "Nope"]).contains("`Mine`, `Other`"));
    // A plant with a mistake: its error, at its line and column.
    let bad = dir.join("bad.rs");
    std::fs::write(
        &bad,
        "flop_runtime::plant! {\n    P {\n        state { x }\n        input { u }\n        dynamics { der(x) = y; }\n        cost { Q = diag(1.0); R = diag(1.0); dtau = 0.5; }\n    }\n}\n",
    )
    .unwrap();
    let e = refused(&["expand", "--file", bad.to_str().unwrap()]);
    assert!(
        e.contains("unknown name `y`") && e.contains("line 5, column 29"),
        "{e}"
    );
    // No file, no argument: clear errors.
    assert!(
        refused(&["expand", "--file", dir.join("missing.rs").to_str().unwrap()])
            .contains("missing.rs")
    );
    assert!(refused(&["expand"]).contains("--file"));
}

/// The scenario files committed under `docs/models/MODEL/scenarios/`: each loads and
/// its settings round-trip; the quick ones run.
#[test]
fn the_committed_scenario_files_load_and_round_trip() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/models");
    let mut seen = 0;
    for s in models::studies::all() {
        let name = s.about().name;
        let Ok(dir) = std::fs::read_dir(root.join(name).join("scenarios")) else {
            continue;
        };
        for entry in dir {
            let path = entry.unwrap().path();
            if path.extension().is_none_or(|x| x != "toml") {
                continue;
            }
            let p = path.to_str().unwrap();
            let printed = ok(&["run", name, "--config", p, "--print-config"]);
            let again = scratch(&format!("committed-{seen}")).join("again.toml");
            std::fs::write(&again, &printed).unwrap();
            assert_eq!(
                printed,
                ok(&[
                    "run",
                    name,
                    "--config",
                    again.to_str().unwrap(),
                    "--print-config"
                ]),
                "{p}"
            );
            seen += 1;
        }
    }
    assert!(seen >= 13, "{seen} committed scenario files");
}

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
fn new_writes_a_crate_once_and_refuses_bad_names_and_full_directories() {
    let dir = scratch("new-crate").join("my-plant");
    let made = ok(&["new", "my-plant", "--dir", dir.to_str().unwrap()]);
    assert!(made.contains("then: cd"), "{made}");
    for file in [
        "Cargo.toml",
        "README.md",
        "src/plant.rs",
        "src/lib.rs",
        "src/main.rs",
        "tests/closed_loop.rs",
        "tests/generated.rs",
        "tests/snapshots/generated__generated_code.snap",
    ] {
        assert!(dir.join(file).is_file(), "no {file}");
    }
    let toml = std::fs::read_to_string(dir.join("Cargo.toml")).unwrap();
    assert!(toml.contains("name = \"my-plant\"") && toml.contains("[workspace]"));
    assert!(toml.contains("opt-level = 1"), "{toml}");
    let main = std::fs::read_to_string(dir.join("src/main.rs")).unwrap();
    assert!(main.contains("use my_plant::{fly, Pendulum};"), "{main}");
    // A second time: the directory is not empty.
    let again = refused(&["new", "my-plant", "--dir", dir.to_str().unwrap()]);
    assert!(again.contains("exists and is not empty"), "{again}");
    let bad = refused(&["new", "My Plant", "--dir", dir.to_str().unwrap()]);
    assert!(bad.contains("is not a crate name"), "{bad}");
    let nowhere = refused(&[
        "new",
        "x",
        "--dir",
        dir.join("x").to_str().unwrap(),
        "--flop",
        "/nonexistent",
    ]);
    assert!(nowhere.contains("no flop checkout"), "{nowhere}");
}
