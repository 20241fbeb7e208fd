//! Campaigns beyond one machine: `flop sweep MODEL --shard i/n` flies the i-th of n
//! contiguous shares of a seeded campaign and writes its runs' records to a shard
//! file; `flop merge MODEL FILES…` joins the shards into the same files, statistics
//! and plots as one run of the whole campaign, bit for bit: every run is seeded by its
//! index alone, and a shard file holds each result to the last bit (Rust prints an f64
//! in the shortest form that parses back to the same value).
//!
//! A scheduler does the distribution (a Slurm array job, a Kubernetes Indexed Job;
//! `docs/cli.md`); this module only splits, writes, reads and joins, and trusts nothing
//! it reads: every field of every line is checked, and a bad one is refused with its
//! file and line.
//!
//! ```text
//! # flop sweep shard
//! # model = cartpole
//! # scenario = hanging
//! # settings = 5f0c…          (a hash of the scenario's settings)
//! # runs = 1000
//! # seed = 0
//! # shard = 2/8
//! index,draw,success,verdict,time_to_upright_s,…
//! 250,9a1b…,true,up,9.31,…
//! ```

use std::ops::Range;
use std::path::Path;

pub use crate::campaign::fingerprint;
use crate::campaign::{Record, MAX_RUNS};
pub use crate::error::ShardError;

/// The i-th of n shares of a campaign (0-based, as Kubernetes' `JOB_COMPLETION_INDEX`;
/// Slurm's `SLURM_ARRAY_TASK_ID` counts from what the array says, `--array=0-7`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// Which share, 0 ≤ index < count.
    pub index: u64,
    /// How many shares, 1 ≤ count ≤ [`MAX_RUNS`].
    pub count: u64,
}

impl Shard {
    /// Parses `i/n` (0 ≤ i < n, 1 ≤ n ≤ [`MAX_RUNS`]), with an error that says what to
    /// write.
    pub fn parse(text: &str) -> Result<Shard, String> {
        let bad = || {
            format!("--shard `{text}`: write i/n with 0 ≤ i < n ≤ {MAX_RUNS}, e.g. --shard 0/4 … --shard 3/4")
        };
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index: u64 = i.trim().parse().map_err(|_| bad())?;
        let count: u64 = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count || count > MAX_RUNS {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The run indices of this share of `runs` runs: a contiguous block, the blocks of
    /// 0/n … (n−1)/n covering 0..runs once.
    pub fn range(&self, runs: u64) -> Range<u64> {
        let at = |k: u64| ((runs as u128 * k as u128) / self.count as u128) as u64;
        at(self.index)..at(self.index + 1)
    }

    /// The file name of this shard's records.
    pub fn file_name(&self) -> String {
        format!("sweep_shard_{}_of_{}.csv", self.index, self.count)
    }
}

/// What a shard file says about the campaign it belongs to.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Header {
    /// The study.
    pub model: String,
    /// The base scenario's name.
    pub scenario: String,
    /// A hash of the scenario's settings (their TOML).
    pub settings: String,
    /// Runs in the whole campaign.
    pub runs: u64,
    /// The campaign's seed.
    pub seed: u64,
    /// This file's share.
    pub shard: Shard,
}

/// The column line of a campaign with these metric keys.
pub fn columns(metrics: &[&str]) -> String {
    let mut line = String::from("index,draw,success,verdict");
    for m in metrics {
        line.push(',');
        line.push_str(m);
    }
    line
}

/// A record as one line of a shard file.
pub fn row(record: &Record) -> String {
    let mut line = format!(
        "{},{},{},{}",
        record.index, record.draw, record.success, record.verdict
    );
    for v in &record.values {
        line.push(',');
        if let Some(v) = v {
            line.push_str(&v.to_string());
        }
    }
    line
}

/// The text of a shard file: the header, the column line, then one line per run.
pub fn write(header: &Header, metrics: &[&str], records: &[Record]) -> String {
    let mut text = format!(
        "# flop sweep shard\n# model = {}\n# scenario = {}\n# settings = {}\n# runs = {}\n# seed = {}\n# shard = {}/{}\n{}\n",
        header.model,
        header.scenario,
        header.settings,
        header.runs,
        header.seed,
        header.shard.index,
        header.shard.count,
        columns(metrics)
    );
    for r in records {
        text.push_str(&row(r));
        text.push('\n');
    }
    text
}

/// A shard file read back and checked line by line.
#[derive(Clone, Debug, PartialEq)]
pub struct ShardFile {
    /// The header.
    pub header: Header,
    /// The runs' records, in index order.
    pub records: Vec<Record>,
}

/// Reads a shard file of study `model` whose metrics are `metrics`: every field is
/// checked (the header's numbers and their bounds, the columns, each row's index,
/// draw, success, verdict and values), a bad one refused with the file and line.
pub fn read(path: &Path, model: &str, metrics: &[&str]) -> Result<ShardFile, ShardError> {
    let name = path.display().to_string();
    let err = |line: Option<usize>, message: String| ShardError {
        file: name.clone(),
        line,
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| err(None, e.to_string()))?;
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    if lines.next().map(|(_, l)| l) != Some("# flop sweep shard") {
        return Err(err(
            Some(1),
            "not a shard file of `flop sweep --shard` (its first line is not `# flop sweep shard`)"
                .into(),
        ));
    }
    let mut field = |key: &str| -> Result<(usize, String), ShardError> {
        let (no, line) = lines
            .next()
            .ok_or_else(|| err(None, format!("ends before the header's `{key}`")))?;
        let value = line
            .strip_prefix("# ")
            .and_then(|l| l.strip_prefix(key))
            .and_then(|l| l.trim_start().strip_prefix('='))
            .ok_or_else(|| err(Some(no), format!("expected `# {key} = …`, found `{line}`")))?;
        Ok((no, value.trim().to_string()))
    };
    let (no, found) = field("model")?;
    if found != model {
        return Err(err(
            Some(no),
            format!("a shard of `{found}`, not of `{model}`"),
        ));
    }
    let (_, scenario) = field("scenario")?;
    let (no, settings) = field("settings")?;
    if settings.len() != 16 || !settings.chars().all(|c| c.is_ascii_hexdigit()) {
        return Err(err(
            Some(no),
            format!("`settings` is `{settings}`, not a 16-digit hex fingerprint"),
        ));
    }
    let whole = |no: usize, key: &str, v: &str| {
        v.parse::<u64>()
            .map_err(|_| err(Some(no), format!("`{key}` is `{v}`, not a whole number")))
    };
    let (no, runs) = field("runs")?;
    let runs = whole(no, "runs", &runs)?;
    if runs == 0 || runs > MAX_RUNS {
        return Err(err(
            Some(no),
            format!("`runs` is {runs}: a campaign has 1 to {MAX_RUNS} runs"),
        ));
    }
    let (no, seed) = field("seed")?;
    let seed = whole(no, "seed", &seed)?;
    let (no, shard) = field("shard")?;
    let shard = Shard::parse(&shard).map_err(|e| err(Some(no), e))?;
    if shard.count > runs {
        return Err(err(
            Some(no),
            format!(
                "shard {}/{} of {runs} runs: a campaign has at most as many shares as runs",
                shard.index, shard.count
            ),
        ));
    }
    let expected = columns(metrics);
    let (no, line) = lines
        .next()
        .ok_or_else(|| err(None, "ends before its column line".into()))?;
    if line != expected {
        return Err(err(
            Some(no),
            format!("the columns are `{line}`, expected `{expected}` (a shard of another study, scenario or version)"),
        ));
    }
    let range = shard.range(runs);
    let mut records = Vec::new();
    for (no, line) in lines {
        let at = |message: String| err(Some(no), message);
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != 4 + metrics.len() {
            return Err(at(format!(
                "{} fields, expected {}",
                fields.len(),
                4 + metrics.len()
            )));
        }
        let index: u64 = fields[0]
            .parse()
            .map_err(|_| at(format!("run index `{}` is not a whole number", fields[0])))?;
        let next = range.start + records.len() as u64;
        if index != next || index >= range.end {
            return Err(at(format!(
                "run {index} where shard {}/{} holds runs {}..{} in order (run {next} expected)",
                shard.index, shard.count, range.start, range.end
            )));
        }
        let draw = fields[1];
        if draw.len() != 16 || !draw.chars().all(|c| c.is_ascii_hexdigit()) {
            return Err(at(format!(
                "`draw` is `{draw}`, not a 16-digit hex fingerprint"
            )));
        }
        let success = match fields[2] {
            "true" => true,
            "false" => false,
            other => return Err(at(format!("`success` is `{other}`, not true or false"))),
        };
        let verdict = fields[3];
        if verdict.is_empty()
            || !verdict
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == ' ')
        {
            return Err(at(format!(
                "`verdict` is `{verdict}`: one word of letters, digits, `-` and spaces"
            )));
        }
        let mut values = Vec::with_capacity(metrics.len());
        for (k, text) in fields[4..].iter().enumerate() {
            if text.is_empty() {
                values.push(None);
                continue;
            }
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() => values.push(Some(v)),
                _ => {
                    return Err(at(format!(
                        "`{}` is `{text}`, not a finite number (or empty)",
                        metrics[k]
                    )))
                }
            }
        }
        records.push(Record {
            index,
            draw: draw.to_string(),
            success,
            verdict: verdict.to_string(),
            values,
            error: None,
        });
    }
    if records.len() as u64 != range.end - range.start {
        return Err(err(
            None,
            format!(
                "shard {}/{} must hold runs {}..{}, it holds {} rows",
                shard.index,
                shard.count,
                range.start,
                range.end,
                records.len()
            ),
        ));
    }
    Ok(ShardFile {
        header: Header {
            model: found,
            scenario,
            settings,
            runs,
            seed,
            shard,
        },
        records,
    })
}

/// Joins the shard files of one campaign: they agree on the study, the scenario and
/// its settings, the runs and the seed, and are the n shares of one split, each once.
/// Returns the campaign's header (with the shard 0/1) and every run's record in index
/// order.
pub fn join(files: Vec<(String, ShardFile)>) -> Result<(Header, Vec<Record>), ShardError> {
    let Some((first_name, first)) = files.first() else {
        return Err(ShardError {
            file: "flop merge".into(),
            line: None,
            message: "needs at least one shard file".into(),
        });
    };
    let expected = first.header.clone();
    let count = expected.shard.count;
    if files.len() as u64 > count {
        return Err(ShardError {
            file: first_name.clone(),
            line: None,
            message: format!(
                "{} files for a campaign of {count} shares: a share is given twice",
                files.len()
            ),
        });
    }
    let mut seen: Vec<Option<&str>> = vec![None; count as usize];
    for (name, file) in &files {
        let h = &file.header;
        for (what, same) in [
            ("model", h.model == expected.model),
            ("scenario", h.scenario == expected.scenario),
            ("settings", h.settings == expected.settings),
            ("runs", h.runs == expected.runs),
            ("seed", h.seed == expected.seed),
            ("shard count", h.shard.count == count),
        ] {
            if !same {
                return Err(ShardError {
                    file: format!("{name} and {first_name}"),
                    line: None,
                    message: format!("shards of different campaigns: their `{what}` differs"),
                });
            }
        }
        if let Some(other) = seen[h.shard.index as usize].replace(name) {
            return Err(ShardError {
                file: format!("{name} and {other}"),
                line: None,
                message: format!("both are shard {}/{count}", h.shard.index),
            });
        }
    }
    let missing: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(i, _)| format!("{i}/{count}"))
        .collect();
    if !missing.is_empty() {
        return Err(ShardError {
            file: "flop merge".into(),
            line: None,
            message: format!("missing shards: {}", missing.join(", ")),
        });
    }
    let mut ordered: Vec<ShardFile> = files.into_iter().map(|(_, f)| f).collect();
    ordered.sort_by_key(|f| f.header.shard.index);
    let records = ordered.into_iter().flat_map(|f| f.records).collect();
    let header = Header {
        shard: Shard { index: 0, count: 1 },
        ..expected
    };
    Ok((header, records))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_cover_every_run_once() {
        for runs in [1, 7, 1000] {
            for count in [1, 3, 8, 13] {
                let all: Vec<u64> = (0..count)
                    .flat_map(|index| Shard { index, count }.range(runs))
                    .collect();
                assert_eq!(all, (0..runs).collect::<Vec<_>>());
            }
        }
    }

    #[test]
    fn bad_shards_say_what_to_write() {
        for bad in [
            "",
            "3",
            "4/4",
            "1/0",
            "-1/2",
            "a/b",
            "1/2/3",
            "0/18446744073709551615",
        ] {
            let e = Shard::parse(bad).unwrap_err();
            assert!(e.contains("i/n"), "{e}");
        }
        assert_eq!(
            Shard::parse(" 2 / 5 ").unwrap(),
            Shard { index: 2, count: 5 }
        );
    }

    fn record(index: u64, values: Vec<Option<f64>>) -> Record {
        Record {
            index,
            draw: "0123456789abcdef".into(),
            success: true,
            verdict: "up".into(),
            values,
            error: None,
        }
    }

    #[test]
    fn a_shard_reads_back_bit_for_bit() {
        let header = Header {
            model: "m".into(),
            scenario: "s".into(),
            settings: fingerprint("x"),
            runs: 4,
            seed: 7,
            shard: Shard { index: 1, count: 2 },
        };
        let records = vec![
            record(2, vec![Some(0.1 + 0.2), None]),
            record(3, vec![Some(-1e-300), Some(5.0)]),
        ];
        let text = write(&header, &["a", "b"], &records);
        let dir = std::env::temp_dir().join(format!("flop-shard-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("s.csv");
        std::fs::write(&path, &text).unwrap();
        let read_back = read(&path, "m", &["a", "b"]).unwrap();
        assert_eq!(read_back.header, header);
        assert_eq!(read_back.records, records);
        // Every field is checked.
        for (bad, what) in [
            ("2,0123456789abcdef,maybe,up,1,", "`success`"),
            ("2,0123456789abcdef,true,up,NaN,", "not a finite number"),
            ("2,0123456789abcdef,true,up,inf,", "not a finite number"),
            ("2,0123456789abcdef,true,,1,", "`verdict`"),
            ("2,xyz,true,up,1,", "`draw`"),
            ("5,0123456789abcdef,true,up,1,", "run 5"),
            ("2,0123456789abcdef,true,up,1", "fields"),
        ] {
            let mut lines: Vec<&str> = text.lines().collect();
            lines[8] = bad;
            std::fs::write(&path, lines.join("\n")).unwrap();
            let e = read(&path, "m", &["a", "b"]).unwrap_err();
            assert_eq!(e.line, Some(9), "{e}");
            assert!(e.message.contains(what), "{bad}: {e}");
        }
        for (line, bad, what) in [
            (4, "# runs = 0", "1 to"),
            (4, "# runs = 18446744073709551615", "1 to"),
            (6, "# shard = 0/1000000000", "i/n"),
            (6, "# shard = 0/5", "at most as many shares as runs"),
            (3, "# settings = zz", "fingerprint"),
        ] {
            let mut lines: Vec<&str> = text.lines().collect();
            lines[line] = bad;
            std::fs::write(&path, lines.join("\n")).unwrap();
            let e = read(&path, "m", &["a", "b"]).unwrap_err();
            assert!(e.message.contains(what), "{bad}: {e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Every way the shards of a merge can disagree is refused, naming the files and
    /// what differs (issue 37, item 12); the shares of one campaign join in index order.
    #[test]
    fn shards_of_different_campaigns_or_splits_do_not_join() {
        let header = |index: u64| Header {
            model: "m".into(),
            scenario: "s".into(),
            settings: fingerprint("x"),
            runs: 4,
            seed: 7,
            shard: Shard { index, count: 2 },
        };
        let file = |h: Header| {
            let range = h.shard.range(h.runs);
            ShardFile {
                records: range.map(|i| record(i, vec![Some(i as f64)])).collect(),
                header: h,
            }
        };
        let named = |name: &str, f: ShardFile| (name.to_string(), f);
        // In any order, the shares join into the whole campaign.
        let (whole, records) = join(vec![
            named("b.csv", file(header(1))),
            named("a.csv", file(header(0))),
        ])
        .unwrap();
        assert_eq!(whole.shard, Shard { index: 0, count: 1 });
        let indices: Vec<u64> = records.iter().map(|r| r.index).collect();
        assert_eq!(indices, [0, 1, 2, 3]);
        type Change = fn(&mut Header);
        let differs: [(&str, Change); 6] = [
            ("model", |h| h.model = "n".into()),
            ("scenario", |h| h.scenario = "t".into()),
            ("settings", |h| h.settings = fingerprint("y")),
            ("runs", |h| h.runs = 6),
            ("seed", |h| h.seed = 8),
            ("shard count", |h| h.shard.count = 3),
        ];
        for (what, change) in differs {
            let mut other = header(1);
            change(&mut other);
            let e = join(vec![
                named("a.csv", file(header(0))),
                named("b.csv", file(other)),
            ])
            .unwrap_err();
            assert_eq!(e.file, "b.csv and a.csv", "{what}: {e}");
            assert!(
                e.message.contains(&format!("`{what}` differs")),
                "{what}: {e}"
            );
        }
        let e = join(vec![
            named("a.csv", file(header(0))),
            named("b.csv", file(header(1))),
            named("c.csv", file(header(1))),
        ])
        .unwrap_err();
        assert!(e.message.contains("a share is given twice"), "{e}");
        let e = join(vec![
            named("a.csv", file(header(0))),
            named("c.csv", file(header(0))),
        ])
        .unwrap_err();
        assert!(e.message.contains("both are shard 0/2"), "{e}");
        let e = join(vec![named("b.csv", file(header(1)))]).unwrap_err();
        assert!(e.message.contains("missing shards: 0/2"), "{e}");
        let e = join(Vec::new()).unwrap_err();
        assert!(e.message.contains("at least one shard file"), "{e}");
    }
}
