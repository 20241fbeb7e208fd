//! A campaign's figures from its records: the success rate with its 95 % Wilson
//! interval, the tally of how runs ended, quantiles of each metric, the worst runs with
//! the command that replays each, and whether the seeds are held out or the tuning
//! set's; written as `sweep.csv` and a histogram per metric. The same records, whether
//! flown in one process or merged from shards, give the same text and files, bit for
//! bit.

use crate::campaign::{CampaignPlan, Record, TuningSeeds, Worse};
use crate::error::StudyError;
use crate::output::{fixed, Output};
use crate::plot::histogram_svg;
use crate::say;

/// The z-value of a two-sided 95 % interval.
const Z95: f64 = 1.959_963_984_540_054;

/// The 95 % Wilson score interval of `successes` in `runs` trials, as fractions
/// (E. B. Wilson, 1927): unlike the normal approximation it stays inside [0, 1] and is
/// not empty at 0 or `runs` successes.
pub fn wilson(successes: u64, runs: u64) -> (f64, f64) {
    if runs == 0 {
        return (0.0, 1.0);
    }
    let n = runs as f64;
    let p = successes as f64 / n;
    let z2 = Z95 * Z95;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = Z95 / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    // At 0 or `runs` successes the bound is exactly 0 or 1 (the formula's rounding
    // would leave 1 − 1e-16).
    let lo = if successes == 0 {
        0.0
    } else {
        (centre - half).max(0.0)
    };
    let hi = if successes == runs {
        1.0
    } else {
        (centre + half).min(1.0)
    };
    (lo, hi)
}

/// The q-quantile of sorted values (nearest rank), `None` when there are none.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    Some(sorted[((sorted.len() - 1) as f64 * q).round() as usize])
}

/// A success rate over some runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rate {
    /// Runs.
    pub runs: u64,
    /// Successes among them.
    pub successes: u64,
    /// The 95 % Wilson interval, as fractions.
    pub interval: (f64, f64),
}

impl Rate {
    /// The rate of the records that `keep` selects.
    pub fn of(records: &[Record], keep: impl Fn(&Record) -> bool) -> Rate {
        let kept: Vec<&Record> = records.iter().filter(|r| keep(r)).collect();
        let successes = kept.iter().filter(|r| r.success).count() as u64;
        let runs = kept.len() as u64;
        Rate {
            runs,
            successes,
            interval: wilson(successes, runs),
        }
    }

    /// The share of successes (0 with no runs).
    pub fn share(&self) -> f64 {
        if self.runs == 0 {
            0.0
        } else {
            self.successes as f64 / self.runs as f64
        }
    }

    /// `k of n, p % (95 % interval a-b %)`.
    pub fn text(&self) -> String {
        format!(
            "{} of {}, {} % (95 % interval {}-{} %)",
            self.successes,
            self.runs,
            fixed(100.0 * self.share(), 1),
            fixed(100.0 * self.interval.0, 1),
            fixed(100.0 * self.interval.1, 1)
        )
    }
}

/// What a campaign's report needs besides its records.
#[derive(Clone, Debug)]
pub struct Context<'a> {
    /// The program (`flop`).
    pub program: &'a str,
    /// The study.
    pub study: &'a str,
    /// The base scenario.
    pub scenario: &'a str,
    /// The scenario file merged over it, if any.
    pub config: Option<&'a str>,
    /// Runs in the campaign.
    pub runs: u64,
    /// Its seed.
    pub seed: u64,
}

impl Context<'_> {
    /// The command that flies run `index` alone, with its files.
    pub fn replay(&self, index: u64) -> String {
        let config = self
            .config
            .map_or(String::new(), |c| format!(" --config {c}"));
        format!(
            "{} run {} --scenario {}{config} --run {index} --seed {}",
            self.program, self.study, self.scenario, self.seed
        )
    }
}

/// How the campaign's seeds stand to the seeds the study was tuned on.
fn provenance(tuning: Option<TuningSeeds>, seed: u64, runs: u64) -> String {
    match tuning {
        None => "no constant of the study was chosen on a campaign's runs".into(),
        Some(t) if t.base != seed => format!(
            "held out: the study's constants were chosen on runs 0-{} of seed {}",
            t.runs.saturating_sub(1),
            t.base
        ),
        Some(t) if runs <= t.runs => format!(
            "NOT held out: these are runs of the tuning set (the constants were chosen on runs 0-{} of seed {}); use another --seed for a held-out figure",
            t.runs.saturating_sub(1),
            t.base
        ),
        Some(t) => format!(
            "partly held out: runs 0-{} of seed {} are the tuning set's, runs {}-{} are held out (figures of both below)",
            t.runs - 1,
            t.base,
            t.runs,
            runs - 1
        ),
    }
}

/// Prints the campaign's figures and stages `sweep.csv` and the histograms in `out`.
pub fn report(
    plan: &CampaignPlan,
    cx: &Context<'_>,
    records: &[Record],
    out: &mut Output,
) -> Result<(), StudyError> {
    say!(
        "{} sweep of `{}`: {} runs, seed {}",
        cx.study,
        cx.scenario,
        cx.runs,
        cx.seed
    );
    say!("seeds: {}", provenance(plan.tuning_seeds, cx.seed, cx.runs));
    say!("each run: {}", plan.draws);
    say!("success: {}", plan.success);
    let all = Rate::of(records, |_| true);
    say!("succeeded: {}", all.text());
    if let Some(t) = plan
        .tuning_seeds
        .filter(|t| t.base == cx.seed && cx.runs > t.runs)
    {
        let tuning = Rate::of(records, |r| r.index < t.runs);
        let held = Rate::of(records, |r| r.index >= t.runs);
        say!(
            "  held out (runs {}-{}): {}",
            t.runs,
            cx.runs - 1,
            held.text()
        );
        say!("  tuning set (runs 0-{}): {}", t.runs - 1, tuning.text());
    }
    // How the runs ended, most frequent first (ties by name), successes marked.
    let mut tally: Vec<(String, bool, u64)> = Vec::new();
    for r in records {
        match tally
            .iter_mut()
            .find(|(v, s, _)| *v == r.verdict && *s == r.success)
        {
            Some(entry) => entry.2 += 1,
            None => tally.push((r.verdict.clone(), r.success, 1)),
        }
    }
    tally.sort_by(|a, b| b.2.cmp(&a.2).then(a.0.cmp(&b.0)));
    let parts: Vec<String> = tally
        .iter()
        .map(|(v, s, n)| format!("{v} {n}{}", if *s { "" } else { " (failed)" }))
        .collect();
    say!("ended: {}", parts.join(", "));
    // Quantiles of each metric over the runs that measured it.
    let label_width = plan
        .metrics
        .iter()
        .map(|m| label(m).chars().count())
        .max()
        .unwrap_or(0)
        .max(6);
    say!(
        "{:<label_width$} {:>10} {:>10} {:>10} {:>10} {:>10} {:>7}",
        "metric",
        "min",
        "5 %",
        "median",
        "95 %",
        "max",
        "runs"
    );
    let mut sorted_values = Vec::with_capacity(plan.metrics.len());
    for (k, m) in plan.metrics.iter().enumerate() {
        let mut values: Vec<f64> = records.iter().filter_map(|r| r.values[k]).collect();
        values.sort_by(f64::total_cmp);
        let q = |p: f64| quantile(&values, p).map_or("-".to_string(), |v| fixed(v, m.decimals));
        say!(
            "{:<label_width$} {:>10} {:>10} {:>10} {:>10} {:>10} {:>7}",
            label(m),
            q(0.0),
            q(0.05),
            q(0.5),
            q(0.95),
            q(1.0),
            values.len()
        );
        sorted_values.push(values);
    }
    // The worst runs: failures first, then by the ranking metric.
    let rank = plan.metrics.get(plan.rank_by);
    let badness = |r: &Record| -> f64 {
        let v = rank.and_then(|_| r.values.get(plan.rank_by).copied().flatten());
        match (rank.map(|m| m.worse), v) {
            (Some(Worse::Higher), Some(v)) => v,
            (Some(Worse::Lower), Some(v)) => -v,
            _ => f64::INFINITY,
        }
    };
    let mut order: Vec<&Record> = records.iter().collect();
    order.sort_by(|a, b| {
        a.success
            .cmp(&b.success)
            .then(badness(b).total_cmp(&badness(a)))
            .then(a.index.cmp(&b.index))
    });
    let worst: Vec<&Record> = order.into_iter().take(5).collect();
    if !worst.is_empty() {
        say!(
            "worst runs{}:",
            rank.map_or(String::new(), |m| format!(
                " (failures first, then by {})",
                m.label
            ))
        );
        for r in worst {
            let value = rank
                .and_then(|m| r.values[plan.rank_by].map(|v| (m, v)))
                .map_or(String::new(), |(m, v)| {
                    format!(", {} {}{}", m.label, fixed(v, m.decimals), unit(m))
                });
            let error = r.error.as_ref().map_or(String::new(), |e| format!(": {e}"));
            say!("  run {}: {}{value}{error}", r.index, r.verdict);
            say!("    {}", cx.replay(r.index));
        }
    }
    // The per-run CSV and a histogram per metric.
    let mut csv = crate::shard::columns(&plan.metrics.iter().map(|m| m.key).collect::<Vec<_>>());
    csv.push('\n');
    for r in records {
        csv.push_str(&crate::shard::row(r));
        csv.push('\n');
    }
    out.add("sweep.csv", csv.as_bytes())?;
    for (m, values) in plan.metrics.iter().zip(&sorted_values) {
        let svg = histogram_svg(
            &format!(
                "{} sweep of `{}` ({} runs, seed {}): {}",
                cx.study, cx.scenario, cx.runs, cx.seed, m.label
            ),
            &label(m),
            values,
            30,
        )
        .map_err(StudyError::output)?;
        out.add(&format!("sweep_{}.svg", m.key), svg.as_bytes())?;
    }
    Ok(())
}

/// ` [unit]`, or nothing.
fn unit(m: &crate::campaign::Metric) -> String {
    if m.unit.is_empty() {
        String::new()
    } else {
        format!(" {}", m.unit)
    }
}

/// `label [unit]`.
fn label(m: &crate::campaign::Metric) -> String {
    if m.unit.is_empty() {
        m.label.to_string()
    } else {
        format!("{} [{}]", m.label, m.unit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_intervals_match_published_values() {
        // Newcombe (1998), Table I: 81 of 263 → 0.2553-0.3662.
        let (lo, hi) = wilson(81, 263);
        assert!(
            (lo - 0.2553).abs() < 5e-4 && (hi - 0.3662).abs() < 5e-4,
            "{lo} {hi}"
        );
        // 0 of 10 → 0-0.2775; 10 of 10 → 0.7225-1.
        let (lo, hi) = wilson(0, 10);
        assert!(lo == 0.0 && (hi - 0.2775).abs() < 5e-4, "{hi}");
        let (lo, hi) = wilson(10, 10);
        assert!((lo - 0.7225).abs() < 5e-4 && hi == 1.0, "{lo}");
    }

    #[test]
    fn quantiles_are_nearest_ranks() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(quantile(&v, 0.5), Some(3.0));
        assert_eq!(quantile(&v, 0.0), Some(1.0));
        assert_eq!(quantile(&v, 1.0), Some(5.0));
        assert_eq!(quantile(&[], 0.5), None);
    }

    #[test]
    fn provenance_says_whether_the_seeds_are_held_out() {
        let t = Some(TuningSeeds { base: 0, runs: 200 });
        assert!(provenance(t, 1, 200).starts_with("held out"));
        assert!(provenance(t, 0, 200).starts_with("NOT held out"));
        assert!(provenance(t, 0, 1000).starts_with("partly held out"));
        assert!(provenance(None, 0, 10).starts_with("no constant"));
    }
}
