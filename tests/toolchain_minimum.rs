//! Cargo.toml's `rust-version` is the true minimum: the highest `rust-version` that any locked
//! package of the default build (normal and build dependencies, transitively, for this host)
//! declares. A dependency update that raises it fails here until Cargo.toml says so.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::{BTreeSet, HashMap};
use std::path::Path;
use std::process::Command;

use serde_json::Value;

/// "1.88" or "1.88.0" as (major, minor, patch).
fn parse_version(text: &str) -> (u64, u64, u64) {
    let mut parts = text.split('.').map(|p| {
        p.parse::<u64>()
            .unwrap_or_else(|e| panic!("rust-version {text:?}: {e}"))
    });
    let major = parts.next().unwrap_or(0);
    let minor = parts.next().unwrap_or(0);
    let patch = parts.next().unwrap_or(0);
    (major, minor, patch)
}

fn host_triple() -> String {
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".to_owned());
    let out = Command::new(&rustc)
        .arg("-vV")
        .output()
        .unwrap_or_else(|e| panic!("`{rustc} -vV`: {e}"));
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .find_map(|l| l.strip_prefix("host: "))
        .map(str::to_owned)
        .unwrap_or_else(|| panic!("no host line in `{rustc} -vV`"))
}

fn metadata(root: &Path) -> Value {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let out = Command::new(&cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--locked",
            "--filter-platform",
        ])
        .arg(host_triple())
        .current_dir(root)
        .output()
        .unwrap_or_else(|e| panic!("`{cargo} metadata`: {e}"));
    assert!(
        out.status.success(),
        "`cargo metadata --locked` failed (is Cargo.lock up to date?): {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("cargo metadata prints JSON")
}

#[test]
fn rust_version_is_the_highest_of_the_default_builds_dependencies() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let meta = metadata(root);
    let packages: HashMap<&str, &Value> = meta["packages"]
        .as_array()
        .expect("packages")
        .iter()
        .map(|p| (p["id"].as_str().expect("package id"), p))
        .collect();
    let nodes: HashMap<&str, &Value> = meta["resolve"]["nodes"]
        .as_array()
        .expect("resolve.nodes")
        .iter()
        .map(|n| (n["id"].as_str().expect("node id"), n))
        .collect();
    let root_id = meta["resolve"]["root"].as_str().expect("resolve.root");

    // Everything the default build compiles: follow normal and build edges, never dev ones.
    let mut reached = BTreeSet::new();
    let mut stack = vec![root_id];
    while let Some(id) = stack.pop() {
        if !reached.insert(id) {
            continue;
        }
        for dep in nodes[id]["deps"].as_array().expect("deps") {
            let built = dep["dep_kinds"]
                .as_array()
                .expect("dep_kinds")
                .iter()
                .any(|k| k["kind"].as_str() != Some("dev"));
            if built {
                stack.push(dep["pkg"].as_str().expect("dep pkg"));
            }
        }
    }
    reached.remove(root_id);
    assert!(
        reached.len() > 50,
        "only {} packages reached",
        reached.len()
    );

    let (highest, by) = reached
        .iter()
        .filter_map(|id| {
            let p = packages[id];
            let rv = p["rust_version"].as_str()?;
            Some((parse_version(rv), format!("{} {}", p["name"], p["version"])))
        })
        .max()
        .expect("some dependency declares a rust-version");

    let declared = packages[root_id]["rust_version"]
        .as_str()
        .expect("Cargo.toml declares rust-version");
    assert_eq!(
        parse_version(declared),
        highest,
        "Cargo.toml's rust-version is {declared}, but the highest a dependency of the default \
         build declares is {}.{}.{} ({by}): set rust-version to that",
        highest.0,
        highest.1,
        highest.2
    );
}
