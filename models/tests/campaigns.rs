//! The slow tier: the thesis's campaigns on seeds their constants were not chosen on,
//! each held to a requirement: the 95 % Wilson lower bound of its success rate above a
//! stated floor (a floor a better controller only clears more easily), or FLOP's rate
//! above its baseline's. Run by `.ci/run`, in the suite's optimised profile (5 min on 2
//! cores; 4 min with `--release`):
//!
//! ```sh
//! cargo test --workspace --features models/slow --test campaigns
//! ```
//!
//! The floors sit a few points under the held-out lower bounds measured when they were
//! set (in each test's doc): a flight that is chaotic under round-off may land one run
//! differently on another machine, which moves a rate of 200 runs by 0.5 %. The figures
//! themselves are in README.md and `docs/models/`, from `flop sweep`.

use flop_studies::report::Rate;
use flop_studies::scenario::{self, Source};
use flop_studies::{runs, CampaignPlan, Study};
use models::studies::car::CarStudy;
use models::studies::cartpole::CartPoleStudy;
use models::studies::catamaran::CatamaranStudy;
use models::studies::rocket::RocketStudy;

/// The held-out seed of every test: the studies' constants were chosen on seed 0.
const HELD_OUT: u64 = 1;

/// The success rate of `runs` runs of the campaign seeded `seed` round the scenario
/// `name` of `study` with the file `config` merged over it.
fn rate<T: Study>(study: &T, name: &str, config: &str, seed: u64, runs: u64) -> Rate {
    let source = Source {
        text: format!("scenario = \"{name}\"\n{config}"),
        file: "campaigns.rs".into(),
    };
    let loaded = scenario::load(study, None, Some(&source)).unwrap();
    let plan: CampaignPlan = study.campaign(&loaded.scenario).unwrap();
    if let Some(t) = plan.tuning_seeds {
        assert_ne!(
            t.base, seed,
            "{name}: a figure on the tuning seeds is not held out"
        );
    }
    let records = runs::fly(study, &loaded, &plan, seed, 0..runs);
    let errors: Vec<&String> = records.iter().filter_map(|r| r.error.as_ref()).collect();
    assert!(
        errors.is_empty(),
        "{name}: runs stopped with errors: {errors:?}"
    );
    let r = Rate::of(&records, |_| true);
    println!("{} {name} {config:?}: {}", study.about().name, r.text());
    r
}

/// The landing burn under FLOP: 194 of 200 within the limits on seed 1 (93.6-98.6 %);
/// the baseline 112 of 200 (49.1-62.7 %). FLOP's lower bound above 90 %, and above the
/// baseline's upper bound.
#[test]
fn the_landing_burn_lands_a_held_out_campaign_and_beats_its_baseline() {
    let flop = rate(&RocketStudy, "calm", "", HELD_OUT, 200);
    assert!(flop.interval.0 >= 0.90, "{}", flop.text());
    let baseline = rate(
        &RocketStudy,
        "calm",
        "pilot = \"baseline\"\n",
        HELD_OUT,
        200,
    );
    assert!(
        flop.interval.0 > baseline.interval.1,
        "{} against {}",
        flop.text(),
        baseline.text()
    );
}

/// The whole descent from the flip: 192 of 200 within the limits on seed 1
/// (92.3-98.0 %). The lower bound above 88 %.
#[test]
fn the_whole_descent_lands_a_held_out_campaign() {
    let r = rate(&RocketStudy, "descent", "", HELD_OUT, 200);
    assert!(r.interval.0 >= 0.88, "{}", r.text());
}

/// The catamaran's missions: FLOP 200 of 200 on seed 1 (98.1-100 %), line of sight 194
/// of 200 (93.6-98.6 %). FLOP's lower bound above 94 %.
#[test]
fn the_catamaran_reaches_its_target_in_a_held_out_campaign() {
    let flop = rate(&CatamaranStudy, "thesis", "", HELD_OUT, 200);
    assert!(flop.interval.0 >= 0.94, "{}", flop.text());
    let los = rate(
        &CatamaranStudy,
        "thesis",
        "pilot = \"line-of-sight\"\n",
        HELD_OUT,
        200,
    );
    assert!(
        flop.successes >= los.successes,
        "{} against {}",
        flop.text(),
        los.text()
    );
}

/// The car's obstacles through its sensors and estimator, on seed 1, a run succeeding
/// when it keeps the 0.5 m safety margin: the parked car 195 of 200 (94.3-98.9 %), the
/// oncoming car 194 (93.6-98.6 %), the car from behind 197 (95.7-99.5 %), the red-light
/// runner 200 (98.1-100 %); at the cruise weight of 1e5, without contact, 193, 193, 199
/// and 200. The lower bounds above 88, 88, 93 and 95 %.
#[test]
fn the_car_keeps_clear_of_the_obstacles_in_held_out_campaigns() {
    for (name, floor) in [
        ("parked", 0.88),
        ("frontal", 0.88),
        ("rear-end", 0.93),
        ("crossing", 0.95),
    ] {
        let r = rate(&CarStudy, name, "", HELD_OUT, 200);
        assert!(r.interval.0 >= floor, "{name}: {}", r.text());
    }
}

/// The cart-pole's robustness campaign: 998 of 1,000 upright on seed 1 (99.3-99.9 %).
/// The lower bound above 97 %.
#[test]
fn the_cartpole_swings_up_in_a_held_out_campaign() {
    let r = rate(&CartPoleStudy, "hanging", "", HELD_OUT, 1000);
    assert!(r.interval.0 >= 0.97, "{}", r.text());
}

/// Ten laps of Monza under the searched rule stay on the track, the flying laps within
/// 0.05 s of each other and under 201 s each (measured: 200.07 s, 104.5 km/h), the
/// first, from 20 m/s, 4-6.5 s slower.
#[test]
fn ten_laps_of_monza_stay_on_the_track_with_steady_lap_times() {
    use models::car::laps::TRACK_WIDTH;
    use models::car::laps::{drive, LAP_TUNING, MONZA_LAPS, MONZA_RULE, MONZA_START_SPEED};
    use models::car::track::monza;
    let track = monza(TRACK_WIDTH).unwrap();
    let plan = MONZA_RULE
        .plan(&track, &LAP_TUNING, MONZA_START_SPEED)
        .unwrap();
    let laps = drive(
        &track,
        &plan,
        &LAP_TUNING,
        MONZA_START_SPEED,
        MONZA_LAPS,
        MONZA_LAPS as f64 * 230.0,
    )
    .unwrap();
    let times = laps.lap_times();
    println!("{times:?}, worst outside {}", laps.worst_outside);
    assert_eq!(times.len(), 10);
    assert!(laps.stayed_on_track(), "{} m out", laps.worst_outside);
    let flying = &times[1..];
    assert!(flying.iter().all(|t| *t < 201.0), "{flying:?}");
    let spread = flying.iter().cloned().fold(f64::MIN, f64::max)
        - flying.iter().cloned().fold(f64::MAX, f64::min);
    assert!(spread < 0.05, "{spread}");
    assert!(times[0] - times[1] > 4.0 && times[0] - times[1] < 6.5);
    // The engine's power holds the top speed near the up!'s (VW: 160 km/h).
    assert!(laps.speed_range.0 > 39.0 && laps.speed_range.0 < 44.0);
}
