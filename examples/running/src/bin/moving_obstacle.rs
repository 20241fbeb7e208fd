//! A rover crosses the path of a moving obstacle; its controller's obstacle parameters
//! are updated every control period. Exits 1 if the rover comes within the obstacle's
//! radius, or never arrives.

use running::{moving_obstacle, OBSTACLE_RADIUS};

fn main() {
    let report = |sensing: bool| match moving_obstacle(sensing) {
        Ok((_, p)) => {
            println!(
                "{:<32} closest {:.3} m at {:.2} s, arrival {}",
                if sensing {
                    "obstacle position updated"
                } else {
                    "obstacle never sensed"
                },
                p.min_distance,
                p.closest_at,
                p.arrival
                    .map_or("never".to_string(), |t| format!("{t:.2} s")),
            );
            Some(p)
        }
        Err(e) => {
            eprintln!("error: {e}");
            None
        }
    };
    let seen = report(true);
    let _blind = report(false);
    match seen {
        Some(p) if p.min_distance > OBSTACLE_RADIUS && p.arrival.is_some() => {}
        _ => std::process::exit(1),
    }
}
