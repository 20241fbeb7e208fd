//! The example's own plant gets every verb of `flop` from one call: run, compare,
//! sweep, its shards merged bit for bit, a run replayed, tune, expand, and the scenario
//! file's errors at line and column.

use std::path::PathBuf;
use std::process::{Command, Output};

fn own(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_own-study"))
        .args(args)
        .output()
        .expect("own-study runs")
}

fn ok(args: &[&str]) -> String {
    let out = own(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "own-study {}: {err}", args.join(" "));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("own-study-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn every_verb_runs_on_the_users_plant() {
    let dir = scratch("verbs");
    let o = dir.join("out");
    let o = o.to_str().unwrap();
    let quick = dir.join("quick.toml");
    std::fs::write(&quick, "scenario = \"level\"\nhorizon = 60.0\n").unwrap();
    let q = quick.to_str().unwrap();

    let list = ok(&["list"]);
    assert!(list.contains("level  [run compare sweep tune]"), "{list}");
    let run = ok(&["run", "tanks", "--out", o]);
    assert!(run.contains("FLOP  settled within 1 cm from"), "{run}");
    assert!(dir.join("out/tanks/level/run.csv").exists());
    let compare = ok(&["compare", "tanks", "--scenario", "empty", "--out", o]);
    assert!(
        compare.contains("FLOP ") && compare.contains("PI "),
        "{compare}"
    );
    assert!(
        compare.contains("highest level 0.9"),
        "FLOP keeps below the rim: {compare}"
    );

    // A campaign, its two shards merged into the same files, and a run replayed.
    let sweep = ok(&[
        "sweep", "tanks", "--config", q, "--runs", "6", "--seed", "9", "--out", o,
    ]);
    assert!(
        sweep.contains("succeeded: ") && sweep.contains("95 % interval"),
        "{sweep}"
    );
    let whole = std::fs::read(dir.join("out/tanks/level/sweep.csv")).unwrap();
    let shards = dir.join("shards");
    for i in 0..2 {
        ok(&[
            "sweep",
            "tanks",
            "--config",
            q,
            "--runs",
            "6",
            "--seed",
            "9",
            "--shard",
            &format!("{i}/2"),
            "--out",
            shards.to_str().unwrap(),
        ]);
    }
    let merged = dir.join("merged");
    ok(&[
        "merge",
        "tanks",
        "--config",
        q,
        shards
            .join("tanks/level/sweep_shard_0_of_2.csv")
            .to_str()
            .unwrap(),
        shards
            .join("tanks/level/sweep_shard_1_of_2.csv")
            .to_str()
            .unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert_eq!(
        whole,
        std::fs::read(merged.join("tanks/level/sweep.csv")).unwrap()
    );
    let replay = ok(&[
        "run", "tanks", "--config", q, "--run", "4", "--seed", "9", "--out", o,
    ]);
    assert!(
        replay.contains("run 4 of the tanks campaign of `level` seeded 9"),
        "{replay}"
    );

    // Tune, and the tuned scenario runs.
    ok(&["tune", "tanks", "--iterations", "3", "--out", o]);
    let tuned = dir.join("out/tanks/level/tuned.toml");
    ok(&[
        "run",
        "tanks",
        "--config",
        tuned.to_str().unwrap(),
        "--out",
        o,
    ]);

    // Its own plant expanded, and its settings round-tripped.
    assert!(ok(&["expand", "tanks"]).contains("for Tanks"));
    let printed = ok(&["run", "tanks", "--print-config"]);
    std::fs::write(dir.join("printed.toml"), &printed).unwrap();
    let again = ok(&[
        "run",
        "tanks",
        "--config",
        dir.join("printed.toml").to_str().unwrap(),
        "--print-config",
    ]);
    assert_eq!(printed, again);
}

#[test]
fn a_bad_file_of_the_users_study_is_refused_where_it_is_wrong() {
    let dir = scratch("bad");
    for (body, says) in [
        (
            "initial = [0.5, 1.5]\n",
            ":1:17: key `initial[1]`: must be above 0 and at most 1",
        ),
        (
            "pilot = \"mpc\"\n",
            ":1:9: key `pilot`: unknown variant `mpc`",
        ),
        (
            "gains = 1\n",
            ":1:1: key `gains`: `gains` is not a key of the scenario",
        ),
    ] {
        let file = dir.join("bad.toml");
        std::fs::write(&file, body).unwrap();
        let out = own(&[
            "run",
            "tanks",
            "--config",
            file.to_str().unwrap(),
            "--out",
            dir.join("o").to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{body}");
        assert!(err.contains(says), "{body}: {err}");
        assert!(!dir.join("o").exists());
    }
}
