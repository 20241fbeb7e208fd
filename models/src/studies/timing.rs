//! What the studies with a plain closed loop (the scalar plant, the cart-pole) share in
//! their scenario files: the loop's timing, the plant's parameters by name, and their
//! checks.

use std::collections::BTreeMap;

use flop_runtime::PlantParams;
use flop_studies::{Limit, Setting};

use flop_studies::output::shortest;

/// The limits of the timing keys: a horizon of up to a day, a step of up to 1 s, a
/// control period of up to 10 s, Δτ from 1e-12 s (1/Δτ stays finite) to 1e9 s.
pub const TIMING_LIMITS: [Limit; 4] = [
    Limit::above("horizon", 0.0, 86_400.0, "s, the run's length"),
    Limit::above("step", 0.0, 1.0, "s, the integrator's step"),
    Limit::above(
        "control_period",
        0.0,
        10.0,
        "s, a whole multiple of the step",
    ),
    Limit::within("dtau", 1e-12, 1e9, "s, FLOP's Δτ; G = −I/Δτ"),
];

/// Checks that the step fits in the horizon and divides the control period.
pub fn check_timing(horizon: f64, step: f64, control_period: f64) -> Result<(), Setting> {
    if step > horizon {
        return Err(Setting::new(
            "step",
            format!(
                "the step {} s is longer than the horizon {} s: the run would end at t = {} s, not at the horizon; write a step ≤ the horizon (or a longer horizon)",
                shortest(step),
                shortest(horizon),
                shortest(step)
            ),
        ));
    }
    let ratio = control_period / step;
    if (ratio - ratio.round()).abs() > 1e-9 * ratio || ratio.round() < 1.0 {
        return Err(Setting::new(
            "control_period",
            format!(
                "the control period {} s is not a whole multiple of the step {} s",
                shortest(control_period),
                shortest(step)
            ),
        ));
    }
    Ok(())
}

/// Checks that every `u_min[j] ≤ u_max[j]`.
pub fn check_input_limits(u_min: &[f64], u_max: &[f64]) -> Result<(), Setting> {
    for (j, (lo, hi)) in u_min.iter().zip(u_max).enumerate() {
        if lo > hi {
            return Err(Setting::new(
                "u_min",
                format!(
                    "u_min[{j}] = {} is above u_max[{j}] = {}",
                    shortest(*lo),
                    shortest(*hi)
                ),
            ));
        }
    }
    Ok(())
}

/// Checks that a vector setting has `len` entries.
pub fn check_len(key: &str, values: &[f64], len: usize) -> Result<(), Setting> {
    if values.len() != len {
        return Err(Setting::new(
            key,
            format!("needs {len} entries, found {}", values.len()),
        ));
    }
    Ok(())
}

/// The parameters of `plant` by name (every name of [`PlantParams::PARAM_NAMES`]):
/// the `[params]` table of a scenario file.
pub fn params_of<P: PlantParams>(plant: &P) -> BTreeMap<String, f64> {
    P::PARAM_NAMES
        .iter()
        .enumerate()
        .filter_map(|(i, &name)| P::param(plant.params(), i).map(|v| (name.to_string(), v)))
        .collect()
}

/// Writes the table's values into `params`, a plant's parameter struct, by name.
pub fn apply_params<P: PlantParams>(table: &BTreeMap<String, f64>, params: &mut P::Params) {
    for (i, name) in P::PARAM_NAMES.iter().enumerate() {
        if let (Some(value), Some(slot)) = (table.get(*name), P::param_mut(params, i)) {
            *slot = *value;
        }
    }
}

/// Checks that the parameters named in `positive` are > 0 (a mass, a length).
pub fn check_positive_params(
    table: &BTreeMap<String, f64>,
    positive: &[&str],
) -> Result<(), Setting> {
    for name in positive {
        if let Some(&v) = table.get(*name) {
            if !(v > 0.0) {
                return Err(Setting::new(
                    &format!("params.{name}"),
                    format!(
                        "must be > 0 (a mass, a length, a width), found {}",
                        shortest(v)
                    ),
                ));
            }
        }
    }
    Ok(())
}
