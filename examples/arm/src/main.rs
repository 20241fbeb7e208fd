//! `cargo run --release -p arm`: the tip taken to a target with link 2 (its payload)
//! 0.3 kg heavier than the model's, with the disturbance states held at zero (the
//! plain law) and followed (offset-free); then through three goals in the plane past
//! a disc, with and without its penalty, and along a Bézier chain through them (the
//! tuning seed, 7; the tests fly 1-4). `-- --csv FILE` writes the offset-free reach.

use arm::{reach, route, tip, Arm, Compensation, Flight, Obstacle, Route};
use flop_runtime::{Plant, Saturation};

fn main() -> Result<(), arm::ReachError> {
    let csv = match std::env::args().skip(1).collect::<Vec<_>>().as_slice() {
        [] => None,
        [flag, file] if flag == "--csv" => Some(file.clone()),
        _ => return Err("usage: arm [--csv FILE]".into()),
    };
    let model = Arm::default();
    let mut truth = model;
    truth.params.m2 += 0.3;
    let start = [0.2, 0.8];
    let goal = tip(&model, 0.5, 1.1);
    let from = tip(&model, start[0], start[1]);
    println!(
        "tip from ({:.3}, {:.3}) m to ({:.3}, {:.3}) m, link 2 0.3 kg heavier than modelled",
        from[0], from[1], goal[0], goal[1]
    );
    for compensation in [
        Compensation::None,
        Compensation::Integral(0.5),
        Compensation::Disturbance,
    ] {
        let run = reach(&truth, start, goal, 4.0, compensation, 7)?;
        let settle = run
            .trajectory
            .t
            .iter()
            .zip(&run.trajectory.x)
            .rev()
            .find(|(_, x)| {
                let [x, y] = tip(&truth, x[0], x[1]);
                (x - goal[0]).hypot(y - goal[1]) > 1e-3
            });
        println!(
            "{compensation:?}: tip error {:.3} mm after 4 s, within 1 mm after {:.2} s, estimated disturbance ({:.3}, {:.3}) N m",
            run.tip_error * 1e3,
            settle.map_or(0.0, |(t, _)| *t),
            run.disturbance[0],
            run.disturbance[1]
        );
        if let (Some(file), Compensation::Disturbance) = (&csv, compensation) {
            let out = std::io::BufWriter::new(std::fs::File::create(file)?);
            run.trajectory
                .write_csv(out, &Arm::STATE_NAMES, &Arm::INPUT_NAMES)?;
            println!("wrote {file}");
        }
    }
    let goals = [[0.62, 0.60], [0.40, 0.58], [0.35, 0.35]];
    println!("through {goals:?} m past a disc of 3 cm at (0.51, 0.60) m, torques scaled:");
    for (what, weight, how) in [
        (
            "waypoints, penalty 100",
            100.0,
            Route::Waypoints { radius: 1.5e-3 },
        ),
        (
            "waypoints, no penalty",
            0.0,
            Route::Waypoints { radius: 1.5e-3 },
        ),
        (
            "Bezier chain, 1 s legs, penalty 100",
            100.0,
            Route::Bezier { leg: 1.0 },
        ),
    ] {
        let flight = Flight {
            start,
            seconds: 5.0,
            compensation: Compensation::Disturbance,
            seed: 7,
            obstacle: Some(Obstacle {
                centre: [0.51, 0.60],
                radius: 0.03,
                weight,
            }),
            saturation: Saturation::Scale,
        };
        let run = route(&truth, &flight, goals, how)?;
        let closest: Vec<String> = run
            .closest
            .iter()
            .map(|c| format!("{:.2}", c * 1e3))
            .collect();
        println!(
            "{what}: closest to each goal [{}] mm, clearance {:.1} mm, end {:.3} mm",
            closest.join(", "),
            run.clearance * 1e3,
            run.tip_error * 1e3
        );
    }
    Ok(())
}
