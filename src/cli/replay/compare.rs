//! `hodyn replay --expect REF` and `--dump-json FILE`: OUT compared with a reference recording
//! message by message (floats bit for bit, or within `--tol`), and OUT as JSON lines.

use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::Path;
use std::process::ExitCode;

use anyhow::Context as _;
use hodyn::bag::{BagMessage, BagReader};

use super::{ReplayArgs, compared_topics, decode_json};

pub(super) fn dump_json(bag: &Path, path: &Path) -> anyhow::Result<()> {
    let reader = BagReader::open(bag)?;
    let file = std::fs::File::create(path).with_context(|| format!("{}", path.display()))?;
    let mut file = std::io::BufWriter::new(file);
    for message in reader.messages() {
        let message = message?;
        let decoded = match decode_json(&message) {
            Some(Ok(value)) => value,
            Some(Err(err)) => serde_json::json!({ "undecodable": err.to_string() }),
            None => serde_json::Value::Null,
        };
        let line = serde_json::json!({
            "topic": message.topic(),
            "log_time": message.log_time_ns,
            "type": message.schema_name(),
            "message": decoded,
        });
        writeln!(file, "{line}").with_context(|| format!("{}", path.display()))?;
    }
    file.flush()
        .with_context(|| format!("{}", path.display()))?;
    Ok(())
}

/// Messages of the compared topics of a recording, per topic, in log-time order.
fn compared_messages(path: &Path) -> anyhow::Result<BTreeMap<String, Vec<BagMessage>>> {
    let reader = BagReader::open(path)?;
    let mut topics: BTreeMap<String, Vec<BagMessage>> = BTreeMap::new();
    for topic in compared_topics() {
        topics.insert(topic.to_owned(), Vec::new());
    }
    for message in reader.messages() {
        let message = message.with_context(|| format!("reading {}", path.display()))?;
        if let Some(list) = topics.get_mut(message.topic()) {
            list.push(message);
        }
    }
    Ok(topics)
}

/// Most differences listed in the report.
const MAX_LISTED: usize = 10;

/// An empty string when OUT matches REF, else a readable summary of the first differences.
pub(super) fn compare(out: &Path, reference: &Path, tol: f64) -> anyhow::Result<String> {
    let ours = compared_messages(out)?;
    let theirs = compared_messages(reference)?;
    let mut lines = Vec::new();
    let mut listed = 0;
    for (topic, mine) in &ours {
        let empty = Vec::new();
        let refs = theirs.get(topic).unwrap_or(&empty);
        let mut differing = 0usize;
        for (index, (a, b)) in mine.iter().zip(refs).enumerate() {
            if a.data == b.data {
                continue;
            }
            let mut fields = Vec::new();
            match (decode_json(a), decode_json(b)) {
                (Some(Ok(va)), Some(Ok(vb))) => diff_json("", &va, &vb, tol, &mut fields),
                _ => fields.push((
                    "(payload)".to_owned(),
                    "bytes differ".to_owned(),
                    String::new(),
                )),
            }
            if fields.is_empty() {
                continue; // same values, different encoding (e.g. padding): equal
            }
            differing += 1;
            if listed < MAX_LISTED {
                listed += 1;
                let (field, ours, theirs) = &fields[0];
                lines.push(format!(
                    "  {topic}[{index}] (log time {}): {field}: {ours} vs expected {theirs}{}",
                    format_ns(a.log_time_ns),
                    if fields.len() > 1 {
                        format!(" (+{} more fields)", fields.len() - 1)
                    } else {
                        String::new()
                    }
                ));
            }
        }
        if mine.len() != refs.len() {
            lines.push(format!(
                "  {topic}: {} messages, expected {}",
                mine.len(),
                refs.len()
            ));
        }
        if differing > 0 {
            lines.push(format!(
                "  {topic}: {differing} of {} messages differ",
                mine.len().min(refs.len())
            ));
        }
    }
    Ok(lines.join("\n"))
}

fn format_ns(ns: u64) -> String {
    format!("{}.{:09} s", ns / 1_000_000_000, ns % 1_000_000_000)
}

/// Appends (path, ours, expected) of every differing leaf.
fn diff_json(
    path: &str,
    a: &serde_json::Value,
    b: &serde_json::Value,
    tol: f64,
    out: &mut Vec<(String, String, String)>,
) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(ma), Value::Object(mb)) => {
            for (key, va) in ma {
                let sub = if path.is_empty() {
                    key.clone()
                } else {
                    format!("{path}.{key}")
                };
                match mb.get(key) {
                    Some(vb) => diff_json(&sub, va, vb, tol, out),
                    None => out.push((sub, va.to_string(), "(absent)".into())),
                }
            }
        }
        (Value::Array(xa), Value::Array(xb)) => {
            if xa.len() != xb.len() {
                out.push((
                    format!("{path}.len"),
                    xa.len().to_string(),
                    xb.len().to_string(),
                ));
                return;
            }
            for (i, (va, vb)) in xa.iter().zip(xb).enumerate() {
                diff_json(&format!("{path}[{i}]"), va, vb, tol, out);
            }
        }
        (Value::Number(na), Value::Number(nb)) if na.is_f64() || nb.is_f64() => {
            let (x, y) = (
                na.as_f64().unwrap_or(f64::NAN),
                nb.as_f64().unwrap_or(f64::NAN),
            );
            let equal = if tol == 0.0 {
                x.to_bits() == y.to_bits()
            } else {
                (x - y).abs() <= tol * y.abs().max(1.0)
            };
            if !equal {
                out.push((path.to_owned(), format!("{x:e}"), format!("{y:e}")));
            }
        }
        _ => {
            if a != b {
                out.push((path.to_owned(), a.to_string(), b.to_string()));
            }
        }
    }
}

/// `--dump-json` and `--expect` on the written OUT: exit 0, or 1 on differences.
pub fn dump_and_compare(args: &ReplayArgs) -> anyhow::Result<ExitCode> {
    if let Some(path) = &args.dump_json {
        dump_json(&args.out, path)?;
    }
    let Some(reference) = &args.expect else {
        return Ok(ExitCode::SUCCESS);
    };
    let report = compare(&args.out, reference, args.tol)?;
    if report.is_empty() {
        eprintln!(
            "hodyn replay: matches {} (tol {})",
            reference.display(),
            args.tol
        );
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!(
            "hodyn replay: differs from {} (tol {}):\n{report}",
            reference.display(),
            args.tol
        );
        Ok(ExitCode::from(1))
    }
}
