//! Snapshots of the code the macro generates for every plant of every study (read from
//! the registry, so that a new study's plants are snapshotted too), and for the car's
//! object tracker, formatted with prettyplease. CI checks them without updating
//! (`INSTA_UPDATE=no`); review changes locally with `cargo insta review`.

use crate::common;

/// `CartPoleRod` → `cart_pole_rod`: a snapshot's name.
fn snake(name: &str) -> String {
    let mut out = String::new();
    for (i, c) in name.chars().enumerate() {
        if c.is_uppercase() && i > 0 {
            out.push('_');
        }
        out.extend(c.to_lowercase());
    }
    out
}

#[test]
fn every_plant_of_every_study() {
    let mut seen = Vec::new();
    for study in models::studies::all() {
        for plant in study.about().plants {
            let found = flop_studies::expand::invocations(plant.source)
                .unwrap()
                .into_iter()
                .find(|i| i.name == plant.name)
                .unwrap_or_else(|| panic!("{}'s source holds {}", study.about().name, plant.name));
            let code = common::expand_pretty(found.tokens);
            insta::assert_snapshot!(snake(plant.name), code);
            seen.push(plant.name);
        }
    }
    // Each plant once, whichever studies list it.
    let mut unique = seen.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), seen.len(), "{seen:?}");
}

/// The car's object tracker: the constant-velocity plant of its EKF, in no study's list.
#[test]
fn constant_velocity() {
    let (_, tokens) = common::plants("car/tracking.rs")
        .into_iter()
        .find(|(n, _)| n == "ConstantVelocity")
        .expect("car/tracking.rs holds ConstantVelocity");
    insta::assert_snapshot!("constant_velocity", common::expand_pretty(tokens));
}
