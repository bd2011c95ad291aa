//! Generates the Rust message types from the interface files: `msg/` (package `hodyn_msgs`, the
//! single source of truth) and the vendored ROS 2 Jazzy dependencies in `src/msgs/ros/`.
//! The generator itself lives in `src/msgs/idl/`.

// A build script reports failure by panicking with its message: `expect` is its error path.
#![allow(clippy::expect_used)]

#[path = "src/msgs/idl/mod.rs"]
mod idl;

use std::path::{Path, PathBuf};

fn files_with_extension(dir: &Path, extension: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("reading {}: {e}", dir.display()))
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == extension))
        .collect();
    files.sort();
    files
}

/// The `<name>` of a package.xml.
fn package_name(package_xml: &Path) -> String {
    let text = std::fs::read_to_string(package_xml)
        .unwrap_or_else(|e| panic!("reading {}: {e}", package_xml.display()));
    let start = text
        .find("<name>")
        .unwrap_or_else(|| panic!("{}: no <name>", package_xml.display()))
        + "<name>".len();
    let end = text[start..]
        .find("</name>")
        .unwrap_or_else(|| panic!("{}: no </name>", package_xml.display()));
    text[start..start + end].trim().to_string()
}

/// An error and its sources, `: `-separated (each level's Display omits its source's text).
fn chain(error: &dyn std::error::Error) -> String {
    let mut text = error.to_string();
    let mut source = error.source();
    while let Some(cause) = source {
        text.push_str(": ");
        text.push_str(&cause.to_string());
        source = cause.source();
    }
    text
}

fn main() {
    // Cargo runs build scripts in the package root: relative paths keep the generated docs and
    // error messages independent of where the checkout lives.
    let root = PathBuf::new();
    let own_package = package_name(&root.join("msg/package.xml"));
    println!("cargo:rerun-if-changed=msg");
    println!("cargo:rerun-if-changed=src/msgs/ros");
    println!("cargo:rerun-if-changed=src/msgs/idl");

    let mut messages = Vec::new();
    let vendored = root.join("src/msgs/ros");
    let mut vendored_packages: Vec<PathBuf> = std::fs::read_dir(&vendored)
        .unwrap_or_else(|e| panic!("reading {}: {e}", vendored.display()))
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| p.join("msg").is_dir())
        .collect();
    vendored_packages.sort();
    for package_dir in vendored_packages {
        let package = package_dir
            .file_name()
            .and_then(|n| n.to_str())
            .expect("package directory names are UTF-8")
            .to_string();
        for path in files_with_extension(&package_dir.join("msg"), "msg") {
            println!("cargo:rerun-if-changed={}", path.display());
            messages.push(idl::Source {
                package: package.clone(),
                path,
            });
        }
    }
    for path in files_with_extension(&root.join("msg/msg"), "msg") {
        println!("cargo:rerun-if-changed={}", path.display());
        messages.push(idl::Source {
            package: own_package.clone(),
            path,
        });
    }
    let mut services = Vec::new();
    for path in files_with_extension(&root.join("msg/srv"), "srv") {
        println!("cargo:rerun-if-changed={}", path.display());
        services.push(idl::Source {
            package: own_package.clone(),
            path,
        });
    }

    let interfaces = idl::load(&messages, &services).unwrap_or_else(|e| panic!("{}", chain(&e)));
    let code = idl::generate(&interfaces).unwrap_or_else(|e| panic!("{}", chain(&e)));
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("msgs.rs");
    std::fs::write(&out, code).unwrap_or_else(|e| panic!("writing {}: {e}", out.display()));
}
