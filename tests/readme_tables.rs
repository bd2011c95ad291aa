//! The parameter table in README.md and the message reference in docs/interfaces.md are generated
//! from their sources of truth — `hodyn::config::PARAMETERS` with the node's adapter parameters,
//! and `msg/**/*.msg|srv` — and this test fails when either file differs. To rewrite them after a
//! change:
//!
//! ```sh
//! HODYN_README_REGENERATE=1 cargo test --release --test readme_tables
//! ```
//!
//! Each generated part sits between `<!-- generated:NAME … -->` and `<!-- end generated:NAME -->`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use hodyn::config::{PARAMETERS, ParameterValue};
use hodyn::ros::params::ADAPTER_PARAMETERS;

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A table cell: `|` would end the cell.
fn cell(text: &str) -> String {
    text.replace('|', "\\|")
}

fn default_text(value: &ParameterValue) -> String {
    let shown = match value {
        ParameterValue::String(s) if s.is_empty() => "\"\"".to_owned(),
        other => other.to_string(),
    };
    format!("`{}`", cell(&shown))
}

/// The parameter table: the core's parameters in table order, then the node adapter's.
fn parameters_markdown() -> String {
    let mut out = String::from(
        "| parameter | type | default | set while running | what it does |\n|---|---|---|---|---|\n",
    );
    let rows = PARAMETERS
        .iter()
        .map(|p| (p.name, (p.default)(), p.read_only, p.description))
        .chain(
            ADAPTER_PARAMETERS
                .iter()
                .map(|p| (p.name, (p.default)(), p.read_only, p.description)),
        );
    for (name, default, read_only, description) in rows {
        out.push_str(&format!(
            "| `{name}` | {} | {} | {} | {} |\n",
            default.type_name(),
            default_text(&default),
            if read_only { "no" } else { "yes" },
            cell(description)
        ));
    }
    out
}

fn interface_files(dir: &Path, extension: &str) -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("reading {}: {e}", dir.display()))
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == extension))
        .collect();
    files.sort();
    files
}

/// One interface: its leading comment as prose, its definition as a code block. The link is
/// relative to docs/, where the reference lives.
fn interface_markdown(kind: &str, path: &Path) -> String {
    let name = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or_else(|| panic!("{}: not a UTF-8 name", path.display()));
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    let mut prose = Vec::new();
    let mut definition = Vec::new();
    for line in text.lines() {
        let trimmed = line.trim();
        if definition.is_empty() && trimmed.starts_with('#') {
            prose.push(trimmed.trim_start_matches('#').trim().to_owned());
        } else if !trimmed.is_empty() {
            definition.push(line.trim_end().to_owned());
        }
    }
    let relative = path
        .strip_prefix(repo())
        .unwrap_or(path)
        .to_string_lossy()
        .into_owned();
    format!(
        "#### `hodyn_msgs/{kind}/{name}` ([`{relative}`](../{relative}))\n\n{}\n\n```text\n{}\n```\n",
        prose.join(" "),
        definition.join("\n")
    )
}

fn messages_markdown() -> String {
    let mut parts = Vec::new();
    for path in interface_files(&repo().join("msg/msg"), "msg") {
        parts.push(interface_markdown("msg", &path));
    }
    for path in interface_files(&repo().join("msg/srv"), "srv") {
        parts.push(interface_markdown("srv", &path));
    }
    parts.join("\n")
}

/// The text between the markers of `name` (exclusive), as byte offsets into `text` (the contents
/// of `file`, named in the messages).
fn generated_span(file: &str, text: &str, name: &str) -> (usize, usize) {
    let begin_marker = format!("<!-- generated:{name} ");
    let end_marker = format!("<!-- end generated:{name} -->");
    let begin = text
        .find(&begin_marker)
        .unwrap_or_else(|| panic!("{file}: no `{begin_marker}…-->` marker"));
    let begin = begin
        + text[begin..]
            .find("-->\n")
            .unwrap_or_else(|| panic!("{file}: marker `{begin_marker}` not closed"))
        + "-->\n".len();
    let end = text[begin..]
        .find(&end_marker)
        .unwrap_or_else(|| panic!("{file}: no `{end_marker}` after `{begin_marker}`"))
        + begin;
    (begin, end)
}

/// Compares (or, with `HODYN_README_REGENERATE=1`, rewrites) the generated parts of one file;
/// returns what is stale.
fn check_generated(file: &str, parts: &[(&str, String)]) -> Vec<String> {
    let path = repo().join(file);
    let mut text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("reading {file}: {e}"));
    let regenerate = std::env::var_os("HODYN_README_REGENERATE").is_some_and(|v| v == "1");
    let mut stale = Vec::new();
    for (name, want) in parts {
        let (begin, end) = generated_span(file, &text, name);
        if text[begin..end] == **want {
            continue;
        }
        if regenerate {
            text.replace_range(begin..end, want);
        } else {
            let have = &text[begin..end];
            let first_difference = have
                .lines()
                .zip(want.lines())
                .position(|(a, b)| a != b)
                .unwrap_or(have.lines().count().min(want.lines().count()));
            stale.push(format!(
                "{file}, {name}: line {} of the block is {:?}, the source gives {:?}",
                first_difference + 1,
                have.lines().nth(first_difference).unwrap_or("<end>"),
                want.lines().nth(first_difference).unwrap_or("<end>")
            ));
        }
    }
    if regenerate {
        std::fs::write(&path, text).unwrap_or_else(|e| panic!("writing {file}: {e}"));
    }
    stale
}

#[test]
fn parameter_table_and_message_reference_match_their_sources() {
    let mut stale = check_generated("README.md", &[("parameters", parameters_markdown())]);
    stale.extend(check_generated(
        "docs/interfaces.md",
        &[("messages", messages_markdown())],
    ));
    assert!(
        stale.is_empty(),
        "generated text is out of date ({}); regenerate with \
         `HODYN_README_REGENERATE=1 cargo test --release --test readme_tables`",
        stale.join("; ")
    );
}

#[test]
fn every_parameter_and_interface_is_in_the_generated_text() {
    // Guards the generator itself: nothing in the sources is left out.
    let parameters = parameters_markdown();
    for p in PARAMETERS {
        assert!(
            parameters.contains(&format!("| `{}` |", p.name)),
            "{}",
            p.name
        );
    }
    for p in ADAPTER_PARAMETERS {
        assert!(
            parameters.contains(&format!("| `{}` |", p.name)),
            "{}",
            p.name
        );
    }
    let messages = messages_markdown();
    for (dir, ext, kind) in [("msg/msg", "msg", "msg"), ("msg/srv", "srv", "srv")] {
        let files = interface_files(&repo().join(dir), ext);
        assert!(!files.is_empty(), "{dir}: no .{ext} files");
        for file in files {
            let stem = file.file_stem().and_then(|s| s.to_str()).unwrap_or("");
            assert!(
                messages.contains(&format!("`hodyn_msgs/{kind}/{stem}`")),
                "{stem}"
            );
        }
    }
    assert!(
        messages.contains("\n---\n"),
        "services keep their request/response separator"
    );
}
