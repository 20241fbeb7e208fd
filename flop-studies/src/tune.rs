//! `flop tune`: the settings a study lets the search vary ([`TunePlan`]), chosen to
//! minimise the study's score of the scenario's run, by argmin's Nelder-Mead. A
//! positive setting is searched over its logarithm (it stays positive and the simplex
//! moves in ratios); every setting stays within its bounds (a point outside scores as
//! a failed run). The scenario with the best settings is written back as
//! `tuned.toml`, a scenario file that `--config` runs.
//!
//! The weights that define J are not tuned against J: that would change what is being
//! minimised. Runs that fail the study's requirement score [`FAILED_RUN`], so the
//! search moves away from them.

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use toml::Value;

use crate::error::StudyError;
use crate::output::{fixed, shortest};
use crate::say;

/// The score of a run that failed or missed the study's requirement.
pub const FAILED_RUN: f64 = 1e12;

/// The most iterations `--iterations` may ask for.
pub const MAX_ITERATIONS: u64 = 100_000;

/// A setting the search may vary: a number at a key path of the scenario file.
#[derive(Clone, Debug, PartialEq)]
pub struct Knob {
    /// The key's path (`dtau`, `tuning.guidance_time`, `q[1]`).
    pub key: &'static str,
    /// The least value the search may try.
    pub min: f64,
    /// The greatest.
    pub max: f64,
    /// Search over its logarithm (for a positive setting).
    pub log: bool,
}

/// What `flop tune` varies and minimises for a scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct TunePlan {
    /// The settings it varies.
    pub knobs: Vec<Knob>,
    /// What it minimises, for the report (`J(T) of the run, among runs that end
    /// upright`).
    pub score: String,
}

/// The result of a search.
#[derive(Clone, Debug, PartialEq)]
pub struct Tuned {
    /// The settings at the start and their score.
    pub start: (Vec<f64>, f64),
    /// The best settings found and their score.
    pub best: (Vec<f64>, f64),
    /// Closed-loop runs made.
    pub evaluations: u64,
}

/// The number at key path `key` of a scenario's table.
pub fn get(table: &toml::Table, key: &str) -> Option<f64> {
    let mut value = lookup(table, key)?;
    match &mut value {
        Value::Float(x) => Some(*x),
        Value::Integer(n) => Some(*n as f64),
        _ => None,
    }
}

fn lookup(table: &toml::Table, key: &str) -> Option<Value> {
    let mut current = Value::Table(table.clone());
    for part in split(key) {
        current = match (current, part) {
            (Value::Table(t), Part::Key(k)) => t.get(&k)?.clone(),
            (Value::Array(a), Part::Index(i)) => a.get(i)?.clone(),
            _ => return None,
        };
    }
    Some(current)
}

/// Sets the number at key path `key`; false when there is no number there.
pub fn set(table: &mut toml::Table, key: &str, v: f64) -> bool {
    fn walk(value: &mut Value, parts: &[Part], v: f64) -> bool {
        match (parts.split_first(), value) {
            (None, slot @ Value::Float(_)) => {
                *slot = Value::Float(v);
                true
            }
            (Some((Part::Key(k), rest)), Value::Table(t)) => {
                t.get_mut(k).is_some_and(|slot| walk(slot, rest, v))
            }
            (Some((Part::Index(i), rest)), Value::Array(a)) => {
                a.get_mut(*i).is_some_and(|slot| walk(slot, rest, v))
            }
            _ => false,
        }
    }
    let parts = split(key);
    let Some((Part::Key(first), rest)) = parts.split_first() else {
        return false;
    };
    table.get_mut(first).is_some_and(|slot| walk(slot, rest, v))
}

enum Part {
    Key(String),
    Index(usize),
}

fn split(key: &str) -> Vec<Part> {
    let mut out = Vec::new();
    for piece in key.split('.') {
        let mut rest = piece;
        while let Some(open) = rest.find('[') {
            if open > 0 {
                out.push(Part::Key(rest[..open].to_string()));
            }
            let close = rest[open..].find(']').map_or(rest.len(), |c| open + c);
            let index = rest[open + 1..close].parse().unwrap_or(usize::MAX);
            out.push(Part::Index(index));
            rest = rest.get(close + 1..).unwrap_or("");
        }
        if !rest.is_empty() {
            out.push(Part::Key(rest.to_string()));
        }
    }
    out
}

struct Objective<'a, F: Fn(&[f64]) -> f64> {
    score: &'a F,
    knobs: &'a [Knob],
    bar: &'a indicatif::ProgressBar,
    evaluations: &'a std::cell::Cell<u64>,
}

/// A knob's value from the search's coordinate, and back.
fn from_coordinate(k: &Knob, c: f64) -> f64 {
    if k.log {
        c.exp()
    } else {
        c
    }
}

fn to_coordinate(k: &Knob, v: f64) -> f64 {
    if k.log {
        v.ln()
    } else {
        v
    }
}

impl<F: Fn(&[f64]) -> f64> CostFunction for Objective<'_, F> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, p: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        let values: Vec<f64> = self
            .knobs
            .iter()
            .zip(p)
            .map(|(k, &c)| from_coordinate(k, c))
            .collect();
        let inside = self
            .knobs
            .iter()
            .zip(&values)
            .all(|(k, v)| v.is_finite() && (k.min..=k.max).contains(v));
        let j = if inside {
            self.evaluations.set(self.evaluations.get() + 1);
            (self.score)(&values)
        } else {
            FAILED_RUN
        };
        self.bar.inc(1);
        self.bar.set_message(format!("score {}", fixed(j, 5)));
        Ok(if j.is_finite() {
            j.min(FAILED_RUN)
        } else {
            FAILED_RUN
        })
    }
}

/// Minimises `score(values)` from `start` with at most `iterations` Nelder-Mead
/// iterations; the first simplex steps each knob by 1.5× (a log knob) or by a tenth of
/// its range. An error when every run failed: there is nothing to report.
pub fn search(
    knobs: &[Knob],
    start: &[f64],
    score: impl Fn(&[f64]) -> f64,
    iterations: u64,
) -> Result<Tuned, StudyError> {
    let bar = indicatif::ProgressBar::new_spinner();
    let start_j = score(start);
    let x0: Vec<f64> = knobs
        .iter()
        .zip(start)
        .map(|(k, &v)| to_coordinate(k, v))
        .collect();
    let mut simplex = vec![x0.clone()];
    for (i, k) in knobs.iter().enumerate() {
        let mut p = x0.clone();
        let step = if k.log {
            1.5f64.ln()
        } else {
            0.1 * (k.max - k.min)
        };
        // Step inwards when the start sits at its upper bound.
        p[i] += if from_coordinate(k, p[i] + step) <= k.max {
            step
        } else {
            -step
        };
        simplex.push(p);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-6)
        .map_err(|e| StudyError::Tune(e.to_string()))?;
    let evaluations = std::cell::Cell::new(1);
    let objective = Objective {
        score: &score,
        knobs,
        bar: &bar,
        evaluations: &evaluations,
    };
    let result = Executor::new(objective, solver)
        .configure(|state| state.max_iters(iterations))
        .run()
        .map_err(|e| StudyError::Tune(format!("Nelder-Mead: {e}")))?;
    bar.finish_and_clear();
    let state = result.state();
    let best_x: Vec<f64> = state
        .get_best_param()
        .map(|p| {
            knobs
                .iter()
                .zip(p)
                .map(|(k, &c)| from_coordinate(k, c))
                .collect()
        })
        .ok_or_else(|| StudyError::Tune("Nelder-Mead found no point".into()))?;
    let best_j = state.get_best_cost();
    // Never report something worse than where the search started.
    let best = if best_j <= start_j {
        (best_x, best_j)
    } else {
        (start.to_vec(), start_j)
    };
    if !(best.1 < FAILED_RUN) {
        return Err(StudyError::Tune(format!(
            "every one of the {} closed-loop runs failed the study's requirement: there is no tuned setting and no tuned.toml was written; start from other settings (a --config file) or give the runs a longer horizon",
            evaluations.get()
        )));
    }
    Ok(Tuned {
        start: (start.to_vec(), start_j),
        best,
        evaluations: evaluations.get(),
    })
}

/// Prints a search's outcome.
pub fn print(study: &str, plan: &TunePlan, r: &Tuned) {
    let show = |j: f64| {
        if j >= FAILED_RUN {
            "failed".to_string()
        } else {
            fixed(j, 5)
        }
    };
    say!(
        "{study}: Nelder-Mead, {} closed-loop runs; minimised: {}",
        r.evaluations,
        plan.score
    );
    let width = plan
        .knobs
        .iter()
        .map(|k| k.key.len())
        .max()
        .unwrap_or(0)
        .max(5);
    say!("{:<width$} {:>14} {:>14}", "", "start", "tuned");
    for (i, k) in plan.knobs.iter().enumerate() {
        say!(
            "{:<width$} {:>14} {:>14}",
            k.key,
            shortest(r.start.0[i]),
            shortest(r.best.0[i])
        );
    }
    say!(
        "{:<width$} {:>14} {:>14}",
        "score",
        show(r.start.1),
        show(r.best.1)
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn knobs_read_and_write_numbers_by_key_path() {
        let mut t: toml::Table = toml::from_str("a = 1.0\nq = [1.0, 2.0]\n[b]\nc = 3.0\n").unwrap();
        assert_eq!(get(&t, "a"), Some(1.0));
        assert_eq!(get(&t, "q[1]"), Some(2.0));
        assert_eq!(get(&t, "b.c"), Some(3.0));
        assert_eq!(get(&t, "b.d"), None);
        assert!(set(&mut t, "q[1]", 5.0) && set(&mut t, "b.c", 6.0));
        assert!(!set(&mut t, "q[7]", 5.0) && !set(&mut t, "nothing", 1.0));
        assert_eq!((get(&t, "q[1]"), get(&t, "b.c")), (Some(5.0), Some(6.0)));
    }

    #[test]
    fn the_search_finds_a_minimum_within_the_bounds() {
        let knobs = [
            Knob {
                key: "a",
                min: 1e-3,
                max: 1e3,
                log: true,
            },
            Knob {
                key: "b",
                min: -1.0,
                max: 1.0,
                log: false,
            },
        ];
        let score = |v: &[f64]| (v[0].ln() - 2.0f64.ln()).powi(2) + (v[1] - 0.5).powi(2);
        let r = search(&knobs, &[1.0, 0.0], score, 200).unwrap();
        assert!((r.best.0[0] - 2.0).abs() < 1e-2, "{:?}", r.best);
        assert!((r.best.0[1] - 0.5).abs() < 1e-2, "{:?}", r.best);
        assert!(r.best.1 <= r.start.1);
        let never = search(&knobs, &[1.0, 0.0], |_| FAILED_RUN, 5).unwrap_err();
        assert!(never.to_string().contains("every one"), "{never}");
    }
}
