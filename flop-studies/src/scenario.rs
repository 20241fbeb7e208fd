//! The one scenario-file dialect of every study.
//!
//! A scenario is a study's named settings ([`crate::Study::scenario`]) with a TOML
//! file merged over it key by key: tables key by key, any other value (a number, a
//! string, an array) replaced whole. `--print-config` writes every key, with the base
//! scenario's name first (`scenario = "hanging"`), so that a file says which scenario
//! it changes and runs with `--config` alone.
//!
//! Every error says where: `FILE:LINE:COLUMN: key `KEY`: what is wrong and what is
//! allowed`. A key the scenario does not have, a value of the wrong type, a number out
//! of the study's range ([`crate::Limit`]), a value that is not finite, and what the
//! study's own check refuses ([`crate::Study::check`]) are all errors before anything
//! runs or is written.

use toml::de::{DeTable, DeValue};
use toml::{Spanned, Value};

use crate::error::{ConfigError, Setting, StudyError};
use crate::output::shortest;
use crate::study::{Limit, Study};

/// A scenario file as read: its text and the name errors give it.
#[derive(Clone, Debug)]
pub struct Source {
    /// The file's text.
    pub text: String,
    /// Its name (the path as given).
    pub file: String,
}

impl Source {
    /// Reads the file at `path`.
    pub fn read(path: &std::path::Path) -> Result<Source, StudyError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| {
            StudyError::Config(ConfigError {
                file: file.clone(),
                line: None,
                column: None,
                key: None,
                message: format!("cannot read the scenario file: {e}"),
            })
        })?;
        Ok(Source { text, file })
    }
}

/// A scenario loaded and checked: its base's name, its settings, and the file it was
/// read from.
#[derive(Clone, Debug)]
pub struct Loaded<S> {
    /// The base scenario's name.
    pub name: &'static str,
    /// The settings.
    pub scenario: S,
    /// The scenario file merged over the base, if any (for the commands that replay a
    /// run).
    pub config: Option<String>,
}

/// The key a file names its base scenario with.
pub const BASE_KEY: &str = "scenario";

/// The scenario of `study` named `name` (the file's `scenario = ".."`, else the
/// study's first), with the file `source` merged over it, checked whole.
pub fn load<T: Study>(
    study: &T,
    name: Option<&str>,
    source: Option<&Source>,
) -> Result<Loaded<T::Scenario>, StudyError> {
    let Some(source) = source else {
        let name = base_name(study, name)?;
        let scenario = builtin(study, name)?;
        check_whole(study, &scenario, name)?;
        return Ok(Loaded {
            name,
            scenario,
            config: None,
        });
    };
    let text = source.text.as_str();
    let file = source.file.as_str();
    let table = DeTable::parse(text).map_err(|e| toml_error(text, file, &e))?;
    let at = |span: std::ops::Range<usize>, key: &str, message: String| {
        located(text, file, span, Some(key.to_string()), message)
    };
    // The base: the file's `scenario = ".."` or `--scenario`, which must agree.
    let mut named: Option<(&str, std::ops::Range<usize>)> = None;
    for (key, value) in table.get_ref().iter() {
        if key.get_ref() == BASE_KEY {
            match value.get_ref().as_str() {
                Some(s) => named = Some((s, value.span())),
                None => {
                    return Err(at(
                        value.span(),
                        BASE_KEY,
                        format!(
                            "the base scenario's name, a string: one of {}",
                            names(study)
                        ),
                    )
                    .into())
                }
            }
        }
    }
    let name = match (named, name) {
        (Some((in_file, span)), Some(given)) if in_file != given => {
            return Err(at(
                span,
                BASE_KEY,
                format!(
                    "the file changes the scenario `{in_file}` and --scenario says `{given}`: give one of them, or the same name"
                ),
            )
            .into())
        }
        (Some((in_file, span)), _) => study
            .about()
            .scenarios
            .iter()
            .find(|s| s.name == in_file)
            .map(|s| s.name)
            .ok_or_else(|| {
                at(
                    span,
                    BASE_KEY,
                    format!(
                        "unknown {} scenario `{in_file}`; the scenarios are: {}",
                        study.about().name,
                        names(study)
                    ),
                )
            })?,
        (None, given) => base_name(study, given)?,
    };
    let base = builtin(study, name)?;
    let mut merged = to_table(&base)?;
    let mut path = Vec::new();
    for (key, value) in table.get_ref().iter() {
        if key.get_ref() == BASE_KEY {
            continue;
        }
        merge_entry(&mut merged, key, value, &mut path, text, file)?;
    }
    let base_table = to_table(&base)?;
    let scenario: T::Scenario = from_table(&merged, &base_table, text, file, table.get_ref())?;
    check_limits(study, &merged).map_err(|s| locate(s, text, file, table.get_ref()))?;
    study
        .check(&scenario)
        .map_err(|s| locate(s, text, file, table.get_ref()))?;
    Ok(Loaded {
        name,
        scenario,
        config: Some(file.to_string()),
    })
}

/// The scenario's TOML as `--print-config` writes it: its base's name first, then
/// every key, numbers in their shortest form (`1e308`, not 309 digits).
pub fn print_config<S: serde::Serialize>(loaded: &Loaded<S>) -> Result<String, StudyError> {
    let mut table = to_table(&loaded.scenario)?;
    table.insert(BASE_KEY.into(), Value::String(loaded.name.into()));
    Ok(write_toml(&table))
}

/// `table` as TOML text: its plain values first (the base's name, if it has one, the
/// very first), then its tables under `[headers]` and arrays of tables under
/// `[[headers]]`, arrays inline, floats in the shortest form that reads back as the
/// same number. (Written here because the toml crate prints a float's every digit:
/// 1e308 as 309 of them, 1e-10 as `0.0000000001`.)
pub fn write_toml(table: &toml::Table) -> String {
    fn key(k: &str) -> String {
        if !k.is_empty()
            && k.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            k.to_string()
        } else {
            Value::String(k.to_string()).to_string()
        }
    }
    fn number(x: f64) -> String {
        let text = shortest(x);
        if text.contains(['.', 'e', 'n', 'i']) {
            text
        } else {
            format!("{text}.0")
        }
    }
    fn value(v: &Value) -> String {
        match v {
            Value::Float(x) => number(*x),
            Value::Array(items) => {
                let parts: Vec<String> = items.iter().map(value).collect();
                format!("[{}]", parts.join(", "))
            }
            Value::Table(t) => {
                let parts: Vec<String> = t
                    .iter()
                    .map(|(k, v)| format!("{} = {}", key(k), value(v)))
                    .collect();
                format!("{{ {} }}", parts.join(", "))
            }
            other => other.to_string(),
        }
    }
    fn is_table_array(v: &Value) -> bool {
        matches!(v, Value::Array(a) if !a.is_empty() && a.iter().all(Value::is_table))
    }
    fn section(out: &mut String, path: &str, table: &toml::Table) {
        let plain = |v: &Value| !v.is_table() && !is_table_array(v);
        let first = table.get(BASE_KEY).filter(|_| path.is_empty());
        if let Some(v) = first {
            out.push_str(&format!("{} = {}\n", key(BASE_KEY), value(v)));
        }
        for (k, v) in table {
            if plain(v) && !(path.is_empty() && k == BASE_KEY) {
                out.push_str(&format!("{} = {}\n", key(k), value(v)));
            }
        }
        for (k, v) in table {
            let here = if path.is_empty() {
                key(k)
            } else {
                format!("{path}.{}", key(k))
            };
            match v {
                Value::Table(t) => {
                    out.push_str(&format!("\n[{here}]\n"));
                    section(out, &here, t);
                }
                Value::Array(items) if is_table_array(v) => {
                    for item in items {
                        if let Value::Table(t) = item {
                            out.push_str(&format!("\n[[{here}]]\n"));
                            section(out, &here, t);
                        }
                    }
                }
                _ => {}
            }
        }
    }
    let mut out = String::new();
    section(&mut out, "", table);
    out
}

/// The TOML text of a scenario's settings (without its base's name): what a shard's
/// fingerprint hashes.
pub fn settings_text<S: serde::Serialize>(scenario: &S) -> String {
    toml::to_string(scenario).unwrap_or_default()
}

/// Checks a scenario built in code (a campaign's drawn run): the study's limits and
/// its own check, the error naming the key.
pub fn check_drawn<T: Study>(study: &T, scenario: &T::Scenario) -> Result<(), Setting> {
    let table = to_table(scenario).map_err(|e| Setting::whole(e.to_string()))?;
    check_limits(study, &table)?;
    study.check(scenario)
}

/// The names of the study's scenarios, comma-separated.
fn names<T: Study>(study: &T) -> String {
    let names: Vec<&str> = study.about().scenarios.iter().map(|s| s.name).collect();
    names.join(", ")
}

/// The scenario `name` (the first when `None`) as the study lists it.
fn base_name<T: Study>(study: &T, name: Option<&str>) -> Result<&'static str, StudyError> {
    let about = study.about();
    let first = about.scenarios.first().map(|s| s.name);
    let found = match name {
        None => first,
        Some(n) => about.scenarios.iter().find(|s| s.name == n).map(|s| s.name),
    };
    found.ok_or_else(|| StudyError::UnknownScenario {
        study: about.name.to_string(),
        name: name.unwrap_or("").to_string(),
        known: names(study),
    })
}

/// The study's built-in settings of `name`.
fn builtin<T: Study>(study: &T, name: &'static str) -> Result<T::Scenario, StudyError> {
    study
        .scenario(name)
        .ok_or_else(|| StudyError::UnknownScenario {
            study: study.about().name.to_string(),
            name: name.to_string(),
            known: names(study),
        })
}

/// Checks a built-in scenario (no file): what a study's own defaults must pass too.
fn check_whole<T: Study>(study: &T, scenario: &T::Scenario, name: &str) -> Result<(), StudyError> {
    check_drawn(study, scenario).map_err(|s| {
        StudyError::Config(ConfigError {
            file: format!("the built-in scenario `{name}`"),
            line: None,
            column: None,
            key: s.key,
            message: s.message,
        })
    })
}

/// A scenario as a TOML table.
fn to_table<S: serde::Serialize>(scenario: &S) -> Result<toml::Table, StudyError> {
    match Value::try_from(scenario) {
        Ok(Value::Table(t)) => Ok(t),
        Ok(_) => Err(StudyError::output(
            "a scenario must be written as a TOML table",
        )),
        Err(e) => Err(StudyError::output(format!(
            "cannot write the scenario as TOML: {e}"
        ))),
    }
}

/// The kind of a value, for messages.
fn kind(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "a whole number",
        Value::Float(_) => "a number",
        Value::Boolean(_) => "true or false",
        Value::Datetime(_) => "a date",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

/// The kind of a value as the file wrote it, for messages.
fn de_kind(v: &DeValue) -> &'static str {
    match v {
        DeValue::String(_) => "a string",
        DeValue::Integer(_) => "a whole number",
        DeValue::Float(_) => "a number",
        DeValue::Boolean(_) => "true or false",
        DeValue::Datetime(_) => "a date",
        DeValue::Array(_) => "an array",
        DeValue::Table(_) => "a table",
    }
}

/// `base` written as an example of its kind, for messages.
fn example(v: &Value) -> String {
    match v {
        Value::String(s) => format!("\"{s}\""),
        Value::Float(x) => shortest(*x),
        Value::Table(t) => {
            let keys: Vec<&str> = t.keys().map(String::as_str).collect();
            format!("a table of {}", keys.join(", "))
        }
        other => other.to_string(),
    }
}

/// A key path's text: `a.b[2].c`.
fn path_text(path: &[String]) -> String {
    let mut text = String::new();
    for part in path {
        if !part.starts_with('[') && !text.is_empty() {
            text.push('.');
        }
        text.push_str(part);
    }
    text
}

/// Merges the file's `key = value` into `base`, the key path so far `path`.
fn merge_entry(
    base: &mut toml::Table,
    key: &Spanned<std::borrow::Cow<'_, str>>,
    value: &Spanned<DeValue<'_>>,
    path: &mut Vec<String>,
    text: &str,
    file: &str,
) -> Result<(), ConfigError> {
    let name = key.get_ref().to_string();
    path.push(name.clone());
    let here = path_text(path);
    let result = match base.get_mut(&name) {
        None => {
            let known: Vec<&str> = base.keys().map(String::as_str).collect();
            let within = if path.len() == 1 {
                "the scenario".to_string()
            } else {
                format!("`[{}]`", path_text(&path[..path.len() - 1]))
            };
            let hint = if path.len() > 1 && known.is_empty() {
                String::new()
            } else {
                format!("; the keys of {within} are: {}", known.join(", "))
            };
            Err(located(
                text,
                file,
                key.span(),
                Some(here),
                format!("`{name}` is not a key of {within}{hint}"),
            ))
        }
        Some(slot) => merge_value(slot, value, path, text, file),
    };
    path.pop();
    result
}

/// Merges the file's `value` over `slot` (tables key by key, the rest replaced).
fn merge_value(
    slot: &mut Value,
    value: &Spanned<DeValue<'_>>,
    path: &mut Vec<String>,
    text: &str,
    file: &str,
) -> Result<(), ConfigError> {
    if let (Value::Table(base), DeValue::Table(over)) = (&mut *slot, value.get_ref()) {
        for (k, v) in over.iter() {
            merge_entry(base, k, v, path, text, file)?;
        }
        return Ok(());
    }
    *slot = convert(value, Some(slot), path, text, file)?;
    Ok(())
}

/// The file's `value` as a TOML value shaped like `like` (the base's value there, if
/// any): a whole number where the base has a number becomes a number; a table's keys
/// must be the base's.
fn convert(
    value: &Spanned<DeValue<'_>>,
    like: Option<&Value>,
    path: &mut Vec<String>,
    text: &str,
    file: &str,
) -> Result<Value, ConfigError> {
    let wrong = |like: &Value| {
        located(
            text,
            file,
            value.span(),
            Some(path_text(path)),
            format!(
                "expected {} (like {}), found {}",
                kind(like),
                example(like),
                de_kind(value.get_ref())
            ),
        )
    };
    let bad_number = || {
        located(
            text,
            file,
            value.span(),
            Some(path_text(path)),
            "this number does not fit in 64 bits".into(),
        )
    };
    Ok(match (value.get_ref(), like) {
        (DeValue::Integer(i), Some(Value::Float(_))) => {
            let n = i64::from_str_radix(i.as_str(), i.radix()).map_err(|_| bad_number())?;
            Value::Float(n as f64)
        }
        (DeValue::Integer(i), None | Some(Value::Integer(_))) => {
            Value::Integer(i64::from_str_radix(i.as_str(), i.radix()).map_err(|_| bad_number())?)
        }
        (DeValue::Float(x), None | Some(Value::Float(_))) => {
            Value::Float(x.as_str().parse().map_err(|_| bad_number())?)
        }
        (DeValue::String(s), None | Some(Value::String(_))) => Value::String(s.to_string()),
        (DeValue::Boolean(b), None | Some(Value::Boolean(_))) => Value::Boolean(*b),
        (DeValue::Datetime(d), None | Some(Value::Datetime(_))) => Value::Datetime(*d),
        (DeValue::Array(items), None | Some(Value::Array(_))) => {
            // The base's first element is the pattern of every element.
            let pattern = match like {
                Some(Value::Array(a)) => a.first().cloned(),
                _ => None,
            };
            let mut out = Vec::with_capacity(items.len());
            for (k, item) in items.iter().enumerate() {
                path.push(format!("[{k}]"));
                let converted = match (&pattern, item.get_ref()) {
                    (Some(Value::Table(p)), DeValue::Table(t)) => {
                        let mut element = p.clone();
                        for (key, v) in t.iter() {
                            merge_entry(&mut element, key, v, path, text, file)?;
                        }
                        // Keys the element does not set keep the pattern's values only
                        // if the file wrote them: an element of a replaced array is
                        // whole, so its missing keys are errors for serde to name.
                        let written: Vec<String> =
                            t.iter().map(|(k, _)| k.get_ref().to_string()).collect();
                        element.retain(|k, _| written.iter().any(|w| w == k));
                        Ok(Value::Table(element))
                    }
                    (pattern, _) => convert(item, pattern.as_ref(), path, text, file),
                };
                path.pop();
                out.push(converted?);
            }
            Value::Array(out)
        }
        (DeValue::Table(t), None) => {
            let mut table = toml::Table::new();
            for (key, v) in t.iter() {
                path.push(key.get_ref().to_string());
                let converted = convert(v, None, path, text, file);
                path.pop();
                table.insert(key.get_ref().to_string(), converted?);
            }
            Value::Table(table)
        }
        (_, Some(like)) => return Err(wrong(like)),
    })
}

/// Reads the merged table as the study's scenario. Serde's errors (a missing key of a
/// replaced array's element, an unknown name of a choice, a tuple of the wrong length)
/// are placed by reading the merged table back from its text, where toml has spans,
/// and finding the key there in the file.
fn from_table<S: serde::de::DeserializeOwned>(
    merged: &toml::Table,
    base: &toml::Table,
    text: &str,
    file: &str,
    user: &DeTable<'_>,
) -> Result<S, ConfigError> {
    let whole = toml::to_string(merged).map_err(|e| ConfigError {
        file: file.to_string(),
        line: None,
        column: None,
        key: None,
        message: format!("cannot write the merged scenario as TOML: {e}"),
    })?;
    toml::from_str::<S>(&whole).map_err(|e| {
        let key = e
            .span()
            .and_then(|span| DeTable::parse(&whole).ok().map(|t| (t, span)))
            .and_then(|(t, span)| key_path_at(t.get_ref(), span.start));
        let message = e.message().to_string();
        // Inside an internally tagged enum serde keeps no spans: find the key whose
        // value, put back to the base's, makes the scenario read.
        let key = key.or_else(|| culprit::<S>(merged, base, user));
        match key {
            Some(path) => locate(
                Setting {
                    key: Some(path),
                    message,
                },
                text,
                file,
                user,
            ),
            None => ConfigError {
                file: file.to_string(),
                line: None,
                column: None,
                key: None,
                message,
            },
        }
    })
}

/// The key path of the file's that makes `merged` fail to read as `S`: the first
/// value the file writes whose replacement by the base's (or removal, where the base
/// has none) lets it read.
fn culprit<S: serde::de::DeserializeOwned>(
    merged: &toml::Table,
    base: &toml::Table,
    user: &DeTable<'_>,
) -> Option<String> {
    fn leaves(table: &DeTable<'_>, path: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
        for (k, v) in table.iter() {
            path.push(k.get_ref().to_string());
            match v.get_ref() {
                DeValue::Table(t) => leaves(t, path, out),
                _ => out.push(path.clone()),
            }
            path.pop();
        }
    }
    fn slot<'a>(table: &'a mut toml::Table, path: &[String]) -> Option<&'a mut Value> {
        let (last, parents) = path.split_last()?;
        let mut t = table;
        for p in parents {
            t = t.get_mut(p)?.as_table_mut()?;
        }
        t.get_mut(last)
    }
    fn value_at<'a>(table: &'a toml::Table, path: &[String]) -> Option<&'a Value> {
        let (last, parents) = path.split_last()?;
        let mut t = table;
        for p in parents {
            t = t.get(p)?.as_table()?;
        }
        t.get(last)
    }
    let mut all = Vec::new();
    leaves(user, &mut Vec::new(), &mut all);
    all.into_iter()
        .find(|path| {
            let mut trial = merged.clone();
            match (slot(&mut trial, path), value_at(base, path)) {
                (Some(v), Some(b)) => *v = b.clone(),
                _ => return false,
            }
            Value::Table(trial).try_into::<S>().is_ok()
        })
        .map(|path| path_text(&path))
}

/// The path of the innermost key whose entry holds byte `offset` of the table's text
/// (a table's entries are searched whatever its own span, which for a `[header]`
/// table is the header's).
fn key_path_at(table: &DeTable<'_>, offset: usize) -> Option<String> {
    fn within(span: &std::ops::Range<usize>, offset: usize) -> bool {
        span.start <= offset && offset < span.end.max(span.start + 1)
    }
    fn search(
        value: &Spanned<DeValue<'_>>,
        offset: usize,
        path: &mut Vec<String>,
        best: &mut Vec<String>,
    ) {
        match value.get_ref() {
            DeValue::Table(t) => entries(t, offset, path, best),
            DeValue::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    path.push(format!("[{i}]"));
                    if within(&v.span(), offset) && path.len() > best.len() {
                        *best = path.clone();
                    }
                    search(v, offset, path, best);
                    path.pop();
                }
            }
            _ => {}
        }
    }
    fn entries(t: &DeTable<'_>, offset: usize, path: &mut Vec<String>, best: &mut Vec<String>) {
        for (k, v) in t.iter() {
            path.push(k.get_ref().to_string());
            if (within(&k.span(), offset) || within(&v.span(), offset)) && path.len() > best.len() {
                *best = path.clone();
            }
            search(v, offset, path, best);
            path.pop();
        }
    }
    let mut best = Vec::new();
    entries(table, offset, &mut Vec::new(), &mut best);
    (!best.is_empty()).then(|| path_text(&best))
}

/// The parts of a key path: `a.b[2].c` → `a`, `b`, `[2]`, `c`.
fn parts(path: &str) -> Vec<String> {
    let mut out = Vec::new();
    for piece in path.split('.') {
        let mut rest = piece;
        if let Some(open) = rest.find('[') {
            if open > 0 {
                out.push(rest[..open].to_string());
            }
            rest = &rest[open..];
            while let Some(close) = rest.find(']') {
                out.push(rest[..=close].to_string());
                rest = &rest[close + 1..];
            }
        } else {
            out.push(rest.to_string());
        }
    }
    out
}

/// The span of the value at key path `path` in the file's table, if the file wrote it
/// (or the span of the nearest enclosing value it wrote, for a key of a replaced
/// array's element).
fn span_of(user: &DeTable<'_>, path: &str) -> Option<std::ops::Range<usize>> {
    let parts = parts(path);
    let (first, rest) = parts.split_first()?;
    let mut current = user
        .iter()
        .find(|(k, _)| k.get_ref() == first.as_str())
        .map(|(_, v)| v)?;
    for part in rest {
        let next = match (current.get_ref(), part.strip_prefix('[')) {
            (DeValue::Array(a), Some(index)) => index
                .trim_end_matches(']')
                .parse::<usize>()
                .ok()
                .and_then(|i| a.get(i)),
            (DeValue::Table(t), None) => t
                .iter()
                .find(|(k, _)| k.get_ref() == part.as_str())
                .map(|(_, v)| v),
            _ => None,
        };
        match next {
            Some(v) => current = v,
            None => break,
        }
    }
    Some(current.span())
}

/// A study's setting error placed in the file: at the key when the file wrote it,
/// else named by its key alone.
fn locate(setting: Setting, text: &str, file: &str, user: &DeTable<'_>) -> ConfigError {
    match setting.key.as_deref().and_then(|k| span_of(user, k)) {
        Some(span) => located(text, file, span, setting.key, setting.message),
        None => ConfigError {
            file: file.to_string(),
            line: None,
            column: None,
            key: setting.key,
            message: match &setting.message {
                m if m.is_empty() => "refused".into(),
                m => format!("{m} (a value the file does not set: the base scenario's)"),
            },
        },
    }
}

/// The numbers at `limit.key` in `table`, with their concrete key paths.
fn numbers_at(table: &toml::Table, key: &str) -> Vec<(String, f64)> {
    fn walk(value: &Value, parts: &[String], path: String, out: &mut Vec<(String, f64)>) {
        let join = |path: &str, part: &str| {
            if path.is_empty() || part.starts_with('[') {
                format!("{path}{part}")
            } else {
                format!("{path}.{part}")
            }
        };
        match (parts.split_first(), value) {
            (None, Value::Float(x)) => out.push((path, *x)),
            (None, Value::Integer(n)) => out.push((path, *n as f64)),
            (None, Value::Array(items)) => {
                for (i, item) in items.iter().enumerate() {
                    walk(item, &[], join(&path, &format!("[{i}]")), out);
                }
            }
            (None, Value::Table(t)) => {
                for (k, v) in t {
                    walk(v, &[], join(&path, k), out);
                }
            }
            (Some((part, rest)), Value::Array(items)) if part == "[*]" => {
                for (i, item) in items.iter().enumerate() {
                    walk(item, rest, join(&path, &format!("[{i}]")), out);
                }
            }
            (Some((part, rest)), Value::Table(t)) => {
                if let Some(v) = t.get(part.as_str()) {
                    walk(v, rest, join(&path, part), out);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(
        &Value::Table(table.clone()),
        &parts(key),
        String::new(),
        &mut out,
    );
    out
}

/// Every number finite, and each limit's numbers within it.
fn check_limits<T: Study>(study: &T, table: &toml::Table) -> Result<(), Setting> {
    fn finite(value: &Value, path: String) -> Result<(), Setting> {
        match value {
            Value::Float(x) if !x.is_finite() => Err(Setting {
                key: Some(path),
                message: format!("must be a finite number, found {}", shortest(*x)),
            }),
            Value::Array(items) => items
                .iter()
                .enumerate()
                .try_for_each(|(i, v)| finite(v, format!("{path}[{i}]"))),
            Value::Table(t) => t.iter().try_for_each(|(k, v)| {
                finite(
                    v,
                    if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    },
                )
            }),
            _ => Ok(()),
        }
    }
    finite(&Value::Table(table.clone()), String::new())?;
    for limit in study.limits() {
        for (path, v) in numbers_at(table, limit.key) {
            if !limit.allows(v) {
                return Err(Setting {
                    key: Some(path),
                    message: range_message(limit, v),
                });
            }
        }
    }
    Ok(())
}

/// What a limit allows, and what was found.
pub fn range_message(limit: &Limit, v: f64) -> String {
    let low = if limit.exclusive_min {
        "above"
    } else {
        "at least"
    };
    format!(
        "must be {low} {} and at most {} ({}), found {}",
        shortest(limit.min),
        shortest(limit.max),
        limit.what,
        shortest(v)
    )
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..floor_char(text, offset)].matches('\n').count() + 1
}

/// The 1-based column, in characters, of byte `offset` of `text`.
fn column_of(text: &str, offset: usize) -> usize {
    let before = &text[..floor_char(text, offset)];
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    before[start..].chars().count() + 1
}

/// `offset` moved down to a character boundary of `text`, at most its length.
fn floor_char(text: &str, offset: usize) -> usize {
    let mut o = offset.min(text.len());
    while !text.is_char_boundary(o) {
        o -= 1;
    }
    o
}

/// An error at byte range `span` of the file.
fn located(
    text: &str,
    file: &str,
    span: std::ops::Range<usize>,
    key: Option<String>,
    message: String,
) -> ConfigError {
    ConfigError {
        file: file.to_string(),
        line: Some(line_of(text, span.start)),
        column: Some(column_of(text, span.start)),
        key,
        message,
    }
}

/// The key of the `key = value` line `line` (1-based) of `text`, if it is one.
fn key_on_line(text: &str, line: usize) -> Option<String> {
    text.lines()
        .nth(line.checked_sub(1)?)
        .and_then(|l| l.split_once('='))
        .map(|(k, _)| k.trim().to_string())
        .filter(|k| !k.is_empty() && k.chars().all(|c| c.is_alphanumeric() || c == '_'))
}

/// The byte offsets of the `[` that open arrays never closed in `text` (outside
/// strings and comments), outermost first.
fn unclosed_brackets(text: &str) -> Vec<usize> {
    let mut open = Vec::new();
    let mut chars = text.char_indices();
    while let Some((i, c)) = chars.next() {
        match c {
            '#' => {
                for (_, c) in chars.by_ref() {
                    if c == '\n' {
                        break;
                    }
                }
            }
            '"' | '\'' => {
                // A string ends at its quote or, unclosed, at the end of its line.
                // Multi-line strings are not followed (no scenario key takes one): a
                // `[` inside one may count, which matters only for an error that is
                // about an array.
                let mut escaped = false;
                for (_, d) in chars.by_ref() {
                    if d == '\n' || (d == c && !escaped) {
                        break;
                    }
                    escaped = c == '"' && d == '\\' && !escaped;
                }
            }
            '[' => open.push(i),
            ']' => {
                open.pop();
            }
            _ => {}
        }
    }
    open
}

/// A TOML syntax error of `text` as a [`ConfigError`]: at toml's own span, except
/// that an array left open (toml notices only where the next key begins) is reported
/// where it opens, with its key.
pub fn toml_error(text: &str, file: &str, e: &toml::de::Error) -> ConfigError {
    let at = e.span().map(|s| s.start);
    let unclosed = at.and_then(|at| {
        unclosed_brackets(text)
            .into_iter()
            .find(|&open| open < at)
            .filter(|_| e.message().contains("array"))
    });
    match (at, unclosed) {
        (Some(at), Some(open)) => {
            let line = line_of(text, open);
            ConfigError {
                file: file.to_string(),
                line: Some(line),
                column: Some(column_of(text, open)),
                key: key_on_line(text, line),
                message: format!(
                    "this array is not closed: end it with `]` (and separate its entries with `,`); toml stopped at line {}, column {}: {}",
                    line_of(text, at),
                    column_of(text, at),
                    e.message()
                ),
            }
        }
        _ => {
            let line = at.map(|at| line_of(text, at));
            ConfigError {
                file: file.to_string(),
                line,
                column: at.map(|at| column_of(text, at)),
                key: line.and_then(|l| key_on_line(text, l)),
                message: e.message().to_string(),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_paths_split_into_their_parts() {
        assert_eq!(parts("a.b[2].c"), ["a", "b", "[2]", "c"]);
        assert_eq!(parts("wind"), ["wind"]);
        assert_eq!(parts("ships[*].speed"), ["ships", "[*]", "speed"]);
        assert_eq!(path_text(&parts("a.b[2].c")), "a.b[2].c");
    }

    #[test]
    fn unclosed_arrays_are_found_outside_strings_and_comments() {
        let text = "a = [1, 2] # [\nb = \"[\"\nq = [[1.0], [2.0\nr = 1\n";
        let open = unclosed_brackets(text);
        let q = text.find("q = [").unwrap() + 4;
        assert_eq!(open, [q, text.find("[2.0").unwrap()]);
        assert_eq!((line_of(text, q), column_of(text, q)), (3, 5));
        assert_eq!(key_on_line(text, 3).as_deref(), Some("q"));
    }

    #[test]
    fn the_file_s_spans_are_found_by_key_path() {
        let text = "horizon = 3.0\n[mission]\nwind = [1.0, 2.0]\n[[mission.ships]]\nx = 5.0\n";
        let t = DeTable::parse(text).unwrap();
        let at = |p: &str| span_of(t.get_ref(), p).map(|s| line_of(text, s.start));
        assert_eq!(at("horizon"), Some(1));
        assert_eq!(at("mission.wind"), Some(3));
        assert_eq!(at("mission.wind[1]"), Some(3));
        assert_eq!(at("mission.ships[0].x"), Some(5));
        assert_eq!(at("nothing"), None);
        let offset = text.find("2.0").unwrap();
        assert_eq!(
            key_path_at(t.get_ref(), offset).as_deref(),
            Some("mission.wind[1]")
        );
    }

    #[test]
    fn scenario_text_round_trips_with_short_numbers() {
        let text = "scenario = \"x\"\na = 1e308\nb = 1e-10\nc = [1.0, 2.5]\nd = 3\ne = \"s\"\n\n[t]\nf = 5.0\n\n[t.u]\ng = true\n\n[[v]]\nh = 0.1\n\n[[v]]\nh = -2.0\n";
        let table: toml::Table = toml::from_str(text).unwrap();
        let written = write_toml(&table);
        assert_eq!(written, text);
        assert_eq!(toml::from_str::<toml::Table>(&written).unwrap(), table);
    }

    #[test]
    fn limits_read_numbers_arrays_and_every_element() {
        let t: toml::Table =
            toml::from_str("a = 1.0\nb = [1.0, 2]\n[[s]]\nv = 3.0\n[[s]]\nv = 4.0\n").unwrap();
        assert_eq!(numbers_at(&t, "a"), [("a".to_string(), 1.0)]);
        assert_eq!(
            numbers_at(&t, "b"),
            [("b[0]".to_string(), 1.0), ("b[1]".to_string(), 2.0)]
        );
        assert_eq!(
            numbers_at(&t, "s[*].v"),
            [("s[0].v".to_string(), 3.0), ("s[1].v".to_string(), 4.0)]
        );
    }
}
