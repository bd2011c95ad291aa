//! The project speaks only of itself: no tracked file outside vendor/ (text, or a file or folder
//! name) tells how it was made — design notes by file name, the papers by nickname, work
//! sessions, issue or stop numbers, branches, the people or agents who wrote it. Comments point to
//! docs/ or cite the papers by title and equation number instead.
//!
//! The forbidden phrases are assembled at run time from pieces, so that this file itself holds
//! none of them; the fixture test shows that the scanner flags each one and none of the allowed
//! look-alikes ("random seeds", "Zenoh session", "helper function", "lead time").
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::process::Command;

use regex::Regex;

/// Joins pieces, so that no forbidden phrase appears literally in this file.
fn j(pieces: &[&str]) -> String {
    pieces.concat()
}

/// (name, regex) of every forbidden pattern. Case-insensitive and word-bounded unless the
/// pattern says otherwise.
fn patterns() -> Vec<(&'static str, Regex)> {
    let spec: Vec<(&'static str, String)> = vec![
        // The design notes by their file name (upper case: docs/design.md is the project's own).
        ("design notes", j(&["DES", r"IGN\.md"])),
        ("design notes", j(&[r"(?i)\bdesign ", "bri", r"ef\b"])),
        ("design notes", j(&[r"(?i)\bdevelopers'? ", "bri", r"ef\b"])),
        // The papers by nickname.
        ("papers' nickname", j(&[r"(?i)\bthe ", "se", r"eds?\b"])),
        ("papers' nickname", j(&[r"(?i)\b", "se", r"eds'"])),
        ("papers' nickname", j(&[r"(?i)\b", "se", r"ed's\b"])),
        ("papers' nickname", j(&[r"(?i)\b", "se", r"ed papers?\b"])),
        // Work sessions, issue numbers, stops.
        ("session", j(&[r"(?i)\b", "ses", r"sions? ?[0-9]+"])),
        ("issue number", j(&[r"(?i)\b", "iss", r"ues? #?[0-9]+"])),
        ("issue number", j(&[r"\(#", r"[0-9]+\)"])),
        ("stop number", j(&[r"(?i)\b", "st", r"ops? [0-9]+\b"])),
        // Branches.
        ("branch", j(&[r"(?i)`[\w./-]+` ", "bra", r"nch(es)?\b"])),
        ("branch", j(&[r"(?i)\b", "bra", r"nch(es)? `[\w./-]+`"])),
        (
            "branch",
            j(&[r"(?i)\bon (the|this|that|a|its) ", "bra", r"nch\b"]),
        ),
        // The people or agents who worked on it.
        (
            "people",
            j(&[
                r"(?i)\b(",
                "le",
                "ad|",
                "hel",
                r"per)s? (",
                "ses",
                r"sions?|engineers?|agents?)\b",
            ]),
        ),
        // The workplace's tools.
        (
            "workplace tools",
            j(&[r"(?i)\bfarm-(", "stu", "dio|", "ben", r"ch)\b"]),
        ),
    ];
    spec.into_iter()
        .map(|(name, re)| {
            let compiled = Regex::new(&re).unwrap_or_else(|e| panic!("pattern {re}: {e}"));
            (name, compiled)
        })
        .collect()
}

/// One forbidden phrase: where, which pattern, the text that matched.
#[derive(Debug)]
struct Hit {
    place: String,
    pattern: &'static str,
    matched: String,
}

/// The hits in one text; `path` names it (file:line).
fn scan_text(path: &str, text: &str, patterns: &[(&'static str, Regex)]) -> Vec<Hit> {
    let mut hits = Vec::new();
    for (number, line) in text.lines().enumerate() {
        for (name, re) in patterns {
            if let Some(m) = re.find(line) {
                hits.push(Hit {
                    place: format!("{path}:{}", number + 1),
                    pattern: name,
                    matched: m.as_str().to_owned(),
                });
            }
        }
    }
    hits
}

/// The hits in a tracked file's name and, if it is text, its content. Binary files (a NUL byte
/// or invalid UTF-8) are checked by name only.
fn scan_file(root: &Path, relative: &str, patterns: &[(&'static str, Regex)]) -> Vec<Hit> {
    let mut hits: Vec<Hit> = scan_text(relative, relative, patterns)
        .into_iter()
        .map(|h| Hit {
            place: format!("{relative} (file name)"),
            ..h
        })
        .collect();
    let bytes = std::fs::read(root.join(relative))
        .unwrap_or_else(|e| panic!("cannot read tracked file {relative}: {e}"));
    if bytes.contains(&0) {
        return hits;
    }
    if let Ok(text) = std::str::from_utf8(&bytes) {
        hits.extend(scan_text(relative, text, patterns));
    }
    hits
}

/// `git ls-files` of the repository, without vendor/ (third-party code, kept as published).
fn tracked_files(root: &Path) -> Vec<String> {
    let out = Command::new("git")
        .args(["ls-files", "-z"])
        .current_dir(root)
        .output()
        .unwrap_or_else(|e| {
            panic!("this test lists the tracked files with `git ls-files` and needs git: {e}")
        });
    assert!(
        out.status.success(),
        "`git ls-files` failed in {} (this test needs a git checkout): {}",
        root.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .split('\0')
        .filter(|p| !p.is_empty() && !p.starts_with("vendor/"))
        // Deleted in the work tree but not yet in the index: nothing to read.
        .filter(|p| root.join(p).exists())
        .map(str::to_owned)
        .collect()
}

fn report(hits: &[Hit]) -> String {
    hits.iter()
        .map(|h| format!("  {}: {} ({:?})", h.place, h.pattern, h.matched))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn tracked_files_speak_only_of_the_project() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let patterns = patterns();
    let files = tracked_files(root);
    assert!(
        files.len() > 100,
        "only {} tracked files listed",
        files.len()
    );
    let hits: Vec<Hit> = files
        .iter()
        .flat_map(|f| scan_file(root, f, &patterns))
        .collect();
    assert!(
        hits.is_empty(),
        "{} place(s) speak of how the project was made (cite docs/ or the papers instead):\n{}",
        hits.len(),
        report(&hits)
    );
}

/// Forbidden phrases, each with the pattern name that must flag it, assembled from pieces.
fn forbidden_lines() -> Vec<(&'static str, String)> {
    vec![
        ("design notes", j(&["see DES", "IGN.md §2 for the math"])),
        ("design notes", j(&["as the design ", "brief says"])),
        ("design notes", j(&["the developers' ", "brief lists them"])),
        ("papers' nickname", j(&["as in the ", "seeds"])),
        ("papers' nickname", j(&["the ", "seed gives no numbers"])),
        ("papers' nickname", j(&["The se", "eds' Table 1"])),
        ("papers' nickname", j(&["the se", "ed's energies"])),
        ("papers' nickname", j(&["from the se", "ed paper"])),
        ("session", j(&["measured in ses", "sion 4"])),
        ("session", j(&["benches/results/ses", "sion4/run.log"])),
        ("issue number", j(&["the bound of iss", "ue #6"])),
        ("issue number", j(&["tolerance from iss", "ue 3"])),
        ("issue number", j(&["the iss", "ues #4 and #6 bound"])),
        ("issue number", j(&["fixed the leak (", "#13)"])),
        ("stop number", j(&["CI failure of st", "op 12"])),
        ("branch", j(&["copied from the `interop` ", "branch"])),
        ("branch", j(&["merged from bra", "nch `driver`"])),
        (
            "branch",
            j(&["measured on the ", "branch before the merge"]),
        ),
        ("people", j(&["the le", "ad engineer asked for it"])),
        ("people", j(&["written by a hel", "per agent"])),
        ("people", j(&["a hel", "per session measured it"])),
        ("workplace tools", j(&["run it in farm-", "studio"])),
    ]
}

/// Look-alikes that are the project's own words and must pass.
const ALLOWED_LINES: &[&str] = &[
    "5 random seeds, fixed so that the test is deterministic",
    "the RNG seeds are fixed",
    "fuzz/corpus/ holds the committed seeds of each target",
    "a Zenoh session per process",
    "@pytest.fixture(scope=\"session\")",
    "a helper function that builds the model",
    "lead time of the recorder",
    "the leading edge of the spline",
    "so that branch of the RNEA runs too",
    "-Cllvm-args=-simplifycfg-branch-fold-threshold=0",
    "docs/design.md#the-acceleration-spline",
    "interpolation paper, eq. (32)",
    "the walkthrough in brief",
    "stop the node with SIGINT; a sudden stop in 0.12 s",
    "issue a request to ~/evaluate",
    "#3: a numbered YAML comment",
];

#[test]
fn the_scanner_flags_every_forbidden_phrase_and_no_allowed_one() {
    let patterns = patterns();
    let dir = std::env::temp_dir().join(format!("hodyn-words-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    // A folder whose name is forbidden too.
    let folder = j(&["ses", "sion4"]);
    std::fs::create_dir_all(dir.join(&folder)).expect("temporary directory");
    let forbidden = forbidden_lines();
    let mut text: String = forbidden.iter().map(|(_, l)| format!("{l}\n")).collect();
    for allowed in ALLOWED_LINES {
        text.push_str(allowed);
        text.push('\n');
    }
    let relative = format!("{folder}/fixture.txt");
    std::fs::write(dir.join(&relative), &text).expect("fixture file");

    let hits = scan_file(&dir, &relative, &patterns);
    let _ = std::fs::remove_dir_all(&dir);

    assert!(
        hits.iter()
            .any(|h| h.place.ends_with("(file name)") && h.pattern == "session"),
        "the folder name {folder:?} is not flagged:\n{}",
        report(&hits)
    );
    for (number, (pattern, line)) in forbidden.iter().enumerate() {
        let place = format!("{relative}:{}", number + 1);
        assert!(
            hits.iter()
                .any(|h| h.place == place && h.pattern == *pattern),
            "{line:?} (line {}) is not flagged as {pattern}:\n{}",
            number + 1,
            report(&hits)
        );
    }
    for (k, allowed) in ALLOWED_LINES.iter().enumerate() {
        let place = format!("{relative}:{}", forbidden.len() + k + 1);
        let wrong: Vec<&Hit> = hits.iter().filter(|h| h.place == place).collect();
        assert!(wrong.is_empty(), "{allowed:?} is flagged: {wrong:?}");
    }
}
