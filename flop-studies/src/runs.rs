//! A campaign's runs flown: in parallel (rayon), each drawn from its own seed, its
//! drawn scenario checked and fingerprinted, its outcome recorded; progress on a
//! terminal, or as plain lines in a batch log.

use std::io::{IsTerminal, Write};
use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::campaign::{fingerprint, CampaignPlan, Record, RunSeed, ERROR_VERDICT};
use crate::scenario::Loaded;
use crate::study::Study;

/// Flies the runs `range` of the campaign seeded `seed` round `loaded`, in parallel,
/// reporting progress; the records in index order.
pub fn fly<T: Study>(
    study: &T,
    loaded: &Loaded<T::Scenario>,
    plan: &CampaignPlan,
    seed: u64,
    range: Range<u64>,
) -> Vec<Record> {
    let progress = Progress::new(study.about().name, range.end - range.start);
    let records = range
        .into_par_iter()
        .map(|index| {
            let record = one(study, loaded, plan, RunSeed { base: seed, index });
            progress.tick();
            record
        })
        .collect();
    progress.finish();
    records
}

/// The drawn scenario of run `run` and its fingerprint.
pub fn drawn<T: Study>(
    study: &T,
    loaded: &Loaded<T::Scenario>,
    run: RunSeed,
) -> (T::Scenario, String) {
    let scenario = study.draw(&loaded.scenario, run);
    // A draw is the loaded scenario with a few numbers changed, and the loaded one
    // serialised (`--print-config`), so this does not fail in practice; should it, the
    // fingerprint is the error's text, which no TOML table is, so that a shard's check
    // still compares like with like.
    let text = toml::to_string(&scenario).unwrap_or_else(|error| format!("not TOML: {error}"));
    (scenario, fingerprint(&text))
}

/// Flies one run and records it.
fn one<T: Study>(
    study: &T,
    loaded: &Loaded<T::Scenario>,
    plan: &CampaignPlan,
    run: RunSeed,
) -> Record {
    let (scenario, draw) = drawn(study, loaded, run);
    let failed = |message: String| Record {
        index: run.index,
        draw: draw.clone(),
        success: false,
        verdict: ERROR_VERDICT.into(),
        values: vec![None; plan.metrics.len()],
        error: Some(message),
    };
    if let Err(e) = crate::scenario::check_drawn(study, &scenario) {
        return failed(format!("the drawn scenario is refused: {e}"));
    }
    match study.outcome(&scenario) {
        Err(e) => failed(e.to_string()),
        Ok(o) if o.values.len() != plan.metrics.len() => failed(format!(
            "the study measured {} values, its campaign has {} metrics",
            o.values.len(),
            plan.metrics.len()
        )),
        Ok(o) => match o.values.iter().flatten().find(|v| !v.is_finite()) {
            Some(v) => failed(format!("the run measured a value that is not finite ({v})")),
            None => Record {
                index: run.index,
                draw,
                success: o.success,
                verdict: o.verdict.into(),
                values: o.values,
                error: None,
            },
        },
    }
}

/// A campaign's progress: a bar on a terminal (stderr), else a plain line every tenth
/// of the runs or every 30 s, whichever comes first (a batch log). Nothing here can
/// stop the campaign: a failure to print is ignored.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    plain: Option<Plain>,
}

struct Plain {
    name: &'static str,
    total: u64,
    done: AtomicU64,
    start: Instant,
    last: Mutex<(Instant, u64)>,
}

impl Progress {
    /// The progress of `total` runs of study `name`.
    pub fn new(name: &'static str, total: u64) -> Self {
        if std::io::stderr().is_terminal() {
            Progress {
                bar: Some(crate::output::progress_bar(total)),
                plain: None,
            }
        } else {
            let now = Instant::now();
            Progress {
                bar: None,
                plain: Some(Plain {
                    name,
                    total,
                    done: AtomicU64::new(0),
                    start: now,
                    last: Mutex::new((now, 0)),
                }),
            }
        }
    }

    /// One more run done.
    pub fn tick(&self) {
        if let Some(bar) = &self.bar {
            bar.inc(1);
        }
        if let Some(p) = &self.plain {
            let done = p.done.fetch_add(1, Ordering::Relaxed) + 1;
            let Ok(mut last) = p.last.lock() else { return };
            let step = (p.total / 10).max(1);
            // Quiet for a campaign of a few seconds; then every tenth or every 30 s.
            let started = p.start.elapsed() >= Duration::from_secs(5);
            let due =
                started && (done - last.1 >= step || last.0.elapsed() >= Duration::from_secs(30));
            if due && done < p.total {
                *last = (Instant::now(), done);
                let elapsed = p.start.elapsed().as_secs_f64();
                let left = elapsed / done as f64 * (p.total - done) as f64;
                let _ = writeln!(
                    std::io::stderr(),
                    "{}: {done} of {} runs, {:.0} s, about {:.0} s left",
                    p.name,
                    p.total,
                    elapsed,
                    left
                );
            }
        }
    }

    /// The campaign is done: the bar is cleared.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
