//! The micro-robot's runs of the docs (`docs/models/microrobot.md`): SFNU through the
//! nine waypoints, and both robots along the four Bézier paths, with perfect state and
//! behind the cameras; prints each run's figures and, with a directory as its
//! argument, writes the plots there (the docs' are `docs/models/microrobot/*.svg`):
//!
//! ```sh
//! cargo run --release -p models --example microrobot -- docs/models/microrobot
//! ```

use flop_studies::Output;
use models::microrobot::mission::{fly_mission, Mission, RobotOutcome, Route};
use models::microrobot::Design;
use models::studies::microrobot::stage_plots;

fn main() -> Result<(), String> {
    let e = |e: flop_studies::StudyError| e.to_string();
    let mut out = match std::env::args().nth(1) {
        Some(dir) => Some(Output::new(dir.into()).map_err(e)?),
        None => None,
    };
    let runs = [
        (Design::Sfnu, Route::Waypoints1, "waypoints"),
        (Design::Sfnu, Route::Waypoints2, "waypoints_2"),
        (Design::Sfnu, Route::Linear, "sfnu_linear"),
        (Design::Sfnu, Route::Horizontal, "sfnu_horizontal"),
        (Design::Sfnu, Route::Vertical, "sfnu_vertical"),
        (Design::Sfnu, Route::Spatial, "sfnu_3d"),
        (Design::Ssnd, Route::Linear, "ssnd_linear"),
        (Design::Ssnd, Route::Horizontal, "ssnd_horizontal"),
        (Design::Ssnd, Route::Vertical, "ssnd_vertical"),
        (Design::Ssnd, Route::Spatial, "ssnd_3d"),
    ];
    for (design, route, name) in runs {
        for camera in [false, true] {
            let mission = Mission {
                camera,
                ..Mission::new(design, route)
            };
            let outcome = fly_mission(&mission).map_err(|e| e.to_string())?;
            let (pitch, yaw) = outcome.attitude_errors();
            let what = match &outcome {
                RobotOutcome::Waypoints(w) => format!(
                    "closest approaches {:.2}-{:.2} mm, final {:.2} mm",
                    w.misses.iter().copied().fold(f64::INFINITY, f64::min),
                    w.misses.iter().copied().fold(0.0, f64::max),
                    w.final_miss
                ),
                RobotOutcome::Path(p) => format!(
                    "RMS {:.2} mm, max {:.2}, final {:.2} ({:.2} below)",
                    p.rms_error, p.max_error, p.final_error, p.final_below
                ),
            };
            models::say!(
                "{name:<16} {:<8} {what}; pitch {:.1}°, yaw {:.1}°",
                if camera { "cameras" } else { "perfect" },
                pitch.to_degrees(),
                yaw.to_degrees()
            );
            // The docs show three runs behind the cameras.
            let plotted = ["waypoints", "sfnu_3d", "ssnd_3d"].contains(&name);
            if let (Some(out), true, true) = (&mut out, camera, plotted) {
                stage_plots(out, name, &mission, &outcome).map_err(e)?;
            }
        }
    }
    match out {
        Some(out) => out.commit().map_err(e),
        None => Ok(()),
    }
}
