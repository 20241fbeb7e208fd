//! Seeded campaigns of the obstacle scenarios: the other vehicle drawn at random per run,
//! each run through the car's sensors and estimator, or with perfect sight ([`Sight`]).

use rand::{Rng, SeedableRng};

use super::obstacles::{scenarios, ObstacleScenario, Placement};

/// What a campaign of runs of one scenario found.
#[derive(Clone, Debug, PartialEq)]
pub struct Campaign {
    /// Runs made.
    pub runs: usize,
    /// Runs without contact.
    pub no_contact: usize,
    /// Runs that kept the safety margin ([`SAFETY_MARGIN`](super::obstacles::SAFETY_MARGIN), 0.5 m): the campaign's
    /// successes.
    pub clear: usize,
    /// Runs without contact that were back in their lane, for good, by the end.
    pub rejoined: usize,
    /// Runs without contact that never left their lane.
    pub in_lane: usize,
    /// Runs the simulator or the estimator refused (counted as failures).
    pub errors: usize,
    /// The smallest clearance over the runs without contact (m; infinite when there are
    /// none).
    pub min_clearance: f64,
    /// The median clearance over all runs (m; 0 for a contact).
    pub median_clearance: f64,
}

impl Campaign {
    /// The share of runs without contact.
    pub fn success_rate(&self) -> f64 {
        self.no_contact as f64 / self.runs.max(1) as f64
    }

    /// The share of runs that kept the safety margin ([`SAFETY_MARGIN`](super::obstacles::SAFETY_MARGIN)).
    pub fn clear_rate(&self) -> f64 {
        self.clear as f64 / self.runs.max(1) as f64
    }
}

/// ObstacleScenario `name` of [`scenarios`] with its other vehicle drawn at random: run `k`
/// of a campaign seeded by `seed` ([`drawn_placement`]). `None` for an unknown name.
pub fn drawn(name: &str, seed: u64, k: u64) -> Option<ObstacleScenario> {
    let mut scenario = scenarios().into_iter().find(|(n, _)| *n == name)?.1;
    drawn_placement(name, seed, k)?.apply(&mut scenario);
    Some(scenario)
}

/// Where run `k` of a campaign of scenario `name` seeded by `seed` puts the other
/// vehicle. What varies, uniformly:
/// - `corner`: where the car is parked (50-130 m along the bend) and its offset in the
///   lane (±0.5 m);
/// - `frontal`: the oncoming car's speed (10-20 m/s), distance (80-160 m) and offset (±0.5 m);
/// - `rear-end`: the car from behind's speed (20-30 m/s) and distance (30-80 m);
/// - `crossing`: the runner's speed (10-20 m/s), when it reaches our lane's centre (±1 s
///   of us at 15 m/s), its side (left or right) and its angle (up to 30° off square).
///
/// `None` for an unknown name.
pub fn drawn_placement(name: &str, seed: u64, k: u64) -> Option<Placement> {
    let mut rng =
        rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let scenario = scenarios().into_iter().find(|(n, _)| *n == name)?.1;
    Some(match name {
        "corner" => Placement {
            along: rng.gen_range(50.0..130.0),
            offset: rng.gen_range(-0.5..0.5),
            heading: 0.0,
            speed: 0.0,
        },
        "frontal" => {
            let speed = rng.gen_range(10.0..20.0);
            Placement {
                along: rng.gen_range(80.0..160.0),
                offset: rng.gen_range(-0.5..0.5),
                heading: std::f64::consts::PI,
                speed,
            }
        }
        "rear-end" => {
            let speed = rng.gen_range(20.0..30.0);
            Placement {
                along: -rng.gen_range(30.0..80.0),
                offset: 0.0,
                heading: 0.0,
                speed,
            }
        }
        "crossing" => {
            let speed: f64 = rng.gen_range(10.0..20.0);
            let junction = 100.0;
            // It reaches our lane's centre `early` seconds before we would at 15 m/s,
            // from the left or the right, up to 30° off square.
            let early: f64 = rng.gen_range(-1.0..1.0);
            let arrival = junction / scenario.start_speed - early;
            use std::f64::consts::{FRAC_PI_2, FRAC_PI_6};
            let side = if rng.gen_bool(0.5) { -1.0 } else { 1.0 };
            let heading = side * FRAC_PI_2 + rng.gen_range(-FRAC_PI_6..FRAC_PI_6);
            let (s, c) = heading.sin_cos();
            let run_up = speed * arrival;
            Placement {
                along: junction - run_up * c,
                offset: -run_up * s,
                heading,
                speed,
            }
        }
        _ => return None,
    })
}

/// How the runs of a campaign see.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sight {
    /// Perfect state and perfect sight of the other vehicle within the sensors' field
    /// of view and range ([`super::obstacles::run`]).
    Perfect,
    /// Through the car's sensors and estimator and the object track, each run with its
    /// own noise seed ([`super::obstacles::run_estimated`]).
    Sensors,
}

/// A campaign of `runs` runs of scenario `name` ([`drawn`]) seeing by `sight`, in
/// parallel (feature `studies`). `None` for an unknown name.
#[cfg(feature = "studies")]
pub fn campaign(name: &str, runs: usize, seed: u64, sight: Sight) -> Option<Campaign> {
    use rayon::prelude::*;
    drawn(name, seed, 0)?;
    // Per run: the clearance, back in lane by the end, never out of it.
    let results: Vec<Option<(f64, bool, bool)>> = (0..runs as u64)
        .into_par_iter()
        .map(|k| {
            let scenario = drawn(name, seed, k)?;
            let o = match sight {
                Sight::Perfect => super::obstacles::run(&scenario).ok()?,
                Sight::Sensors => {
                    super::obstacles::run_estimated(&scenario, seed.wrapping_add(k))
                        .ok()?
                        .outcome
                }
            };
            let rejoined = !o.contact() && o.time_to_return.is_none_or(f64::is_finite);
            Some((o.min_distance, rejoined, o.time_to_return.is_none()))
        })
        .collect();
    let mut clearances: Vec<f64> = results
        .iter()
        .map(|r| r.map_or(0.0, |(d, _, _)| d))
        .collect();
    clearances.sort_by(f64::total_cmp);
    let ok: Vec<&(f64, bool, bool)> = results
        .iter()
        .flatten()
        .filter(|(d, _, _)| *d > 0.0)
        .collect();
    Some(Campaign {
        runs,
        no_contact: ok.len(),
        clear: ok
            .iter()
            .filter(|(d, _, _)| *d >= super::obstacles::SAFETY_MARGIN)
            .count(),
        rejoined: ok.iter().filter(|(_, r, _)| *r).count(),
        in_lane: ok.iter().filter(|(_, _, l)| *l).count(),
        errors: results.iter().filter(|r| r.is_none()).count(),
        min_clearance: ok.iter().map(|(d, _, _)| *d).fold(f64::INFINITY, f64::min),
        median_clearance: clearances.get(runs / 2).copied().unwrap_or(0.0),
    })
}
