//! The plots of `flop run car`: a run's path with the road or the track, its speed,
//! steering, torques and penalty terms; a lap run's path, speed and offset.

use flop_runtime::Trajectory;
use flop_studies::output::shortest;
use flop_studies::{Output, Series, StudyError};

use crate::car::bike::S;
use crate::car::bike::{M, N};
use crate::car::laps::{self, LapOutcome, Manoeuvre};
use crate::car::obstacles::ObstacleScenario;
use crate::car::track::Track;

/// The two lines of our lane and the far edge of the oncoming lane, along the stretch
/// the car drove.
pub(super) fn road_lines(s: &ObstacleScenario, traj: &Trajectory<N, M>) -> Vec<Series<'static>> {
    let road = &s.road;
    let (lo, hi) = traj
        .x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            let at = road.arc_length(x[S.x_pos], x[S.y_pos]);
            (a.min(at), b.max(at))
        });
    let half = road.lane_width / 2.0;
    let line = |offset: f64| -> Vec<(f64, f64)> {
        (0..=200)
            .map(|k| {
                let p = road.pose_at(lo + (hi - lo) * k as f64 / 200.0, offset);
                (p.x, p.y)
            })
            .collect()
    };
    vec![
        Series {
            label: "our lane's right edge",
            points: line(-half),
        },
        Series {
            label: "the lanes' divide",
            points: line(half),
        },
        Series {
            label: "the road's left edge",
            points: line(3.0 * half),
        },
    ]
}

/// The path (with `extra` lines: the road, the other vehicle), speed, inputs and
/// penalty terms of a run, staged as SVG.
pub(super) fn stage_trajectory_plots(
    out: &mut Output,
    prefix: &str,
    name: &str,
    traj: &Trajectory<N, M>,
    extra: Vec<Series>,
) -> Result<(), StudyError> {
    let every = 40; // 10 ms
    let mut paths = vec![Series {
        label: "our car",
        points: traj
            .x
            .iter()
            .step_by(every)
            .map(|x| (x[S.x_pos], x[S.y_pos]))
            .collect(),
    }];
    paths.extend(extra);
    out.path_chart(
        &format!("{prefix}_path.svg"),
        &format!("{name}: the path"),
        &paths,
    )?;
    let over_time = |pick: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
        (0..traj.t.len())
            .step_by(every)
            .map(|k| (traj.t[k], pick(k)))
            .collect()
    };
    out.chart(
        &format!("{prefix}_speed.svg"),
        (&format!("{name}: speed"), "t (s)", "V (m/s)"),
        &[Series {
            label: "V",
            points: over_time(&|k| traj.x[k][3].hypot(traj.x[k][4])),
        }],
    )?;
    out.chart(
        &format!("{prefix}_steering.svg"),
        (&format!("{name}: steering"), "t (s)", "rad"),
        &[
            Series {
                label: "command",
                points: over_time(&|k| traj.u[k][0]),
            },
            Series {
                label: "steering angle δ",
                points: over_time(&|k| traj.x[k][8]),
            },
        ],
    )?;
    out.chart(
        &format!("{prefix}_torques.svg"),
        (&format!("{name}: axle torques"), "t (s)", "N m"),
        &[
            Series {
                label: "rear",
                points: over_time(&|k| traj.u[k][1]),
            },
            Series {
                label: "front",
                points: over_time(&|k| traj.u[k][2]),
            },
        ],
    )?;
    let names = traj.penalty_term_names;
    let terms: Vec<Series> = names
        .iter()
        .filter_map(|term| {
            let values = traj.penalty_term(term)?;
            values.iter().any(|v| *v != 0.0).then(|| Series {
                label: term,
                points: (0..values.len())
                    .step_by(every)
                    .map(|k| (traj.t[k], values[k]))
                    .collect(),
            })
        })
        .collect();
    if !terms.is_empty() {
        out.chart(
            &format!("{prefix}_penalty_terms.svg"),
            (
                &format!("{name}: the penalty's terms (those not 0)"),
                "t (s)",
                "g",
            ),
            &terms,
        )?;
    }
    Ok(())
}

/// A lap run's path between the track's edges, its speed and manoeuvre along the
/// track, and its offset from the centre line, staged as SVG.
pub(super) fn stage_lap_plots(
    out: &mut Output,
    name: &str,
    track: &Track,
    o: &LapOutcome,
) -> Result<(), StudyError> {
    let length = laps::lap_length(track);
    let half = track.width() / 2.0;
    let steps = (length / 2.0).ceil() as usize;
    let edge = |offset: f64| -> Vec<(f64, f64)> {
        (0..=steps)
            .map(|k| {
                let p = track.pose_at(length * k as f64 / steps as f64, offset);
                (p.x, p.y)
            })
            .collect()
    };
    out.path_chart(
        "laps_path.svg",
        &format!("{name}: the path"),
        &[
            Series {
                label: "the car",
                points: o
                    .samples
                    .iter()
                    .map(|s| (s.x[S.x_pos], s.x[S.y_pos]))
                    .collect(),
            },
            Series {
                label: "edge",
                points: edge(half),
            },
            Series {
                label: "edge",
                points: edge(-half),
            },
        ],
    )?;
    let manoeuvre = |m: Manoeuvre| Manoeuvre::ALL.iter().position(|n| *n == m).unwrap_or(0);
    out.chart(
        "laps_speed.svg",
        (
            &format!("{name}: speed, and the manoeuvre (0 accelerate, 40 brake, 80 steer, 120 steer + accelerate)"),
            "distance along the centre line (m)",
            "km/h; manoeuvre",
        ),
        &[
            Series {
                label: "speed",
                points: o.samples.iter().map(|s| (s.distance, 3.6 * s.x[S.u].hypot(s.x[S.v]))).collect(),
            },
            Series {
                label: "manoeuvre",
                points: o.samples.iter().map(|s| (s.distance, 40.0 * manoeuvre(s.manoeuvre) as f64)).collect(),
            },
        ],
    )?;
    out.chart(
        "laps_offset.svg",
        (
            &format!(
                "{name}: offset from the centre line (the edges at ±{} m)",
                shortest(half)
            ),
            "distance along the centre line (m)",
            "m, left > 0",
        ),
        &[Series {
            label: "offset",
            points: o.samples.iter().map(|s| (s.distance, s.offset)).collect(),
        }],
    )?;
    Ok(())
}
