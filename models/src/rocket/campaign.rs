//! Seeded campaigns of landing burns and of whole descents: the weather, the stage's
//! state at ignition (for a landing burn) and the model's errors drawn at random per run;
//! a landing succeeds when its touchdown is within [`LIMITS`].

use rand::{Rng, SeedableRng};

use super::flight::{run_with, Pilot};
use super::landing::{ignition_altitude, Landing, Touchdown, Uncertainty, LIMITS};
use super::mission::{fly, Aiming, Mission};

/// The run `k` of a campaign seeded by `seed`: its own random stream.
fn stream(seed: u64, k: u64) -> rand_chacha::ChaCha8Rng {
    rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ k.wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// A vector of 0-`top` in any direction (north, east).
fn polar(rng: &mut rand_chacha::ChaCha8Rng, top: f64) -> (f64, f64) {
    let (size, towards): (f64, f64) = (
        rng.gen_range(0.0..=top),
        rng.gen_range(-std::f64::consts::PI..=std::f64::consts::PI),
    );
    (size * towards.cos(), size * towards.sin())
}

/// The errors the controller does not know: the dry mass ±5 %, the axial and cross-flow
/// coefficients ±20 %, the thrust ±3 %.
fn errors(rng: &mut rand_chacha::ChaCha8Rng) -> Uncertainty {
    Uncertainty {
        dry_mass: rng.gen_range(0.95..=1.05),
        axial: rng.gen_range(0.8..=1.2),
        cross: rng.gen_range(0.8..=1.2),
        thrust: rng.gen_range(0.97..=1.03),
    }
}

/// The landing of run `k` of a campaign seeded by `seed`: [`Landing::nominal`] with,
/// drawn uniformly,
/// - a wind of 0-50 km/h from any direction;
/// - a descent speed of 200-260 m/s at ignition, and 5-9 t of propellant, the engine lit
///   at the altitude the nominal model's schedule gives for them;
/// - a drift of 0-3 m/s and an offset from the pad of 0-20 m, each in any direction, and
///   a tilt of ±2° towards north;
/// - the stage's dry mass ±5 %, its axial and cross-flow coefficients ±20 %, its thrust
///   ±3 %, which the controller does not know.
pub fn drawn(seed: u64, k: u64) -> Landing {
    let mut rng = stream(seed, k);
    let mut landing = Landing::nominal();
    landing.wind = polar(&mut rng, 50.0 / 3.6);
    landing.descent_speed = rng.gen_range(200.0..=260.0);
    landing.fuel = rng.gen_range(5000.0..=9000.0);
    landing.altitude = ignition_altitude(landing.descent_speed, landing.fuel, &landing.tuning);
    landing.drift = polar(&mut rng, 3.0);
    landing.offset = polar(&mut rng, 20.0);
    landing.tilt = rng.gen_range(-2.0f64..=2.0).to_radians();
    landing.uncertainty = errors(&mut rng);
    landing
}

/// The descent of run `k` of a campaign seeded by `seed`: [`Mission::nominal`] with,
/// drawn uniformly, a wind of 0-50 km/h from any direction at every height, and the
/// stage's dry mass ±5 %, its axial and cross-flow coefficients ±20 %, its thrust ±3 %,
/// which the controller does not know.
pub fn drawn_descent(seed: u64, k: u64) -> Mission {
    let mut rng = stream(seed, k);
    let mut mission = Mission::nominal();
    mission.wind = polar(&mut rng, 50.0 / 3.6);
    mission.uncertainty = errors(&mut rng);
    mission
}

/// What a campaign found.
#[derive(Clone, Debug, PartialEq)]
pub struct Campaign {
    /// Runs made.
    pub runs: usize,
    /// Landings within [`LIMITS`].
    pub landed: usize,
    /// Runs that touched down (within the limits or not).
    pub touched_down: usize,
    /// Touchdowns within every limit except perhaps the miss: the landed ones and the
    /// soft landings off the pad.
    pub soft: usize,
    /// Runs the simulator refused (failures).
    pub errors: usize,
    /// Touchdowns over each limit: down, across, tilt, rate, miss.
    pub over: [usize; 5],
    /// The worst touchdown speed down and across (m/s), tilt (rad) and miss (m) over
    /// the touchdowns.
    pub worst: [f64; 4],
    /// The median propellant burnt (kg).
    pub median_fuel: f64,
    /// The median miss of the soft landings (m; NaN with none).
    pub median_miss: f64,
}

impl Campaign {
    /// The soft landings off the pad: within every limit but the miss.
    pub fn off_the_pad(&self) -> usize {
        self.soft.saturating_sub(self.landed)
    }

    /// The share of runs that landed within the limits.
    pub fn success_rate(&self) -> f64 {
        self.landed as f64 / self.runs.max(1) as f64
    }
}

/// What one run measured: its touchdown's figures (speed down, across, tilt, rate, miss,
/// propellant), or `None` when it did not touch down or the simulator refused it.
type Figures = Option<[f64; 6]>;

/// A touchdown's figures.
fn figures(t: &Touchdown) -> [f64; 6] {
    [
        t.vertical_speed,
        t.horizontal_speed,
        t.tilt,
        t.rate,
        t.miss,
        t.fuel_used,
    ]
}

fn one(seed: u64, k: u64, pilot: &Pilot) -> Result<Figures, ()> {
    let touchdown = run_with(&drawn(seed, k), pilot).map_err(|_| ())?;
    Ok(touchdown.as_ref().map(figures))
}

fn one_descent(seed: u64, k: u64, aiming: Aiming) -> Result<Figures, ()> {
    let mut mission = drawn_descent(seed, k);
    mission.tuning.aiming = aiming;
    let result = fly(&mission).map_err(|_| ())?;
    Ok(result.touchdown.as_ref().map(figures))
}

/// `runs` runs of `one`, in parallel with the feature `studies`.
fn each(
    runs: usize,
    one: impl Fn(u64) -> Result<Figures, ()> + Sync + Send,
) -> Vec<Result<Figures, ()>> {
    #[cfg(feature = "studies")]
    {
        use rayon::prelude::*;
        (0..runs as u64).into_par_iter().map(one).collect()
    }
    #[cfg(not(feature = "studies"))]
    {
        (0..runs as u64).map(one).collect()
    }
}

/// A campaign of `runs` whole descents ([`drawn_descent`]) flown by FLOP, the entry burn
/// aimed by `aiming`, in parallel with the feature `studies`.
pub fn descent_campaign(seed: u64, runs: usize, aiming: Aiming) -> Campaign {
    tally(runs, &each(runs, |k| one_descent(seed, k, aiming)))
}

/// A campaign of `runs` landings ([`drawn`]) flown by `pilot`, in parallel with the
/// feature `studies`.
pub fn campaign(seed: u64, runs: usize, pilot: &Pilot) -> Campaign {
    tally(runs, &each(runs, |k| one(seed, k, pilot)))
}

/// What `runs` runs' results add up to.
fn tally(runs: usize, results: &[Result<Figures, ()>]) -> Campaign {
    let touched: Vec<[f64; 6]> = results.iter().flatten().flatten().copied().collect();
    let limits = [
        LIMITS.vertical_speed,
        LIMITS.horizontal_speed,
        LIMITS.tilt,
        LIMITS.rate,
        LIMITS.miss,
    ];
    let mut over = [0; 5];
    for f in &touched {
        for k in 0..5 {
            over[k] += usize::from(f[k] > limits[k]);
        }
    }
    let mut worst = [0.0f64; 4];
    for f in &touched {
        worst[0] = worst[0].max(f[0]);
        worst[1] = worst[1].max(f[1]);
        worst[2] = worst[2].max(f[2]);
        worst[3] = worst[3].max(f[4]);
    }
    let mut fuel: Vec<f64> = touched.iter().map(|f| f[5]).collect();
    fuel.sort_by(f64::total_cmp);
    let within = |f: &&[f64; 6], upto: usize| (0..upto).all(|k| f[k] <= limits[k]);
    let mut misses: Vec<f64> = touched
        .iter()
        .filter(|f| within(f, 4))
        .map(|f| f[4])
        .collect();
    misses.sort_by(f64::total_cmp);
    Campaign {
        runs,
        landed: touched.iter().filter(|f| within(f, 5)).count(),
        touched_down: touched.len(),
        soft: touched.iter().filter(|f| within(f, 4)).count(),
        errors: results.iter().filter(|r| r.is_err()).count(),
        over,
        worst,
        median_fuel: fuel.get(fuel.len() / 2).copied().unwrap_or(f64::NAN),
        median_miss: misses.get(misses.len() / 2).copied().unwrap_or(f64::NAN),
    }
}
