//! `hodyn recover IN OUT` end to end: summary line, complete output, exit status 2 on errors.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod bag_support;

use std::process::Command;

use hodyn::bag::{BagReader, BagWriter, ReadMode};

fn hodyn() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hodyn"))
}

fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("hodyn-bag-recover-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn recovers_a_truncated_file() {
    let dir = temp_dir("ok");
    let input = dir.join("cut.mcap");
    let output = dir.join("recovered.mcap");
    let mut writer = BagWriter::create(&input).unwrap();
    for i in 0..300u64 {
        writer
            .write(
                "joint_accelerations",
                &bag_support::joint_accelerations(i as i64),
                i,
            )
            .unwrap();
        if i % 100 == 99 {
            writer.flush().unwrap();
        }
    }
    drop(writer.finish().unwrap());
    let full = std::fs::read(&input).unwrap();
    // Cut in the middle of the summary: every message survives, the footer is gone.
    let summary_start = mcap::read::footer(&full).unwrap().summary_start as usize;
    std::fs::write(&input, &full[..summary_start + 20]).unwrap();

    let out = hodyn()
        .arg("recover")
        .arg(&input)
        .arg(&output)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(stdout.lines().count(), 1, "{stdout}");
    assert!(
        stdout.contains("recovered 300 messages on 1 channels"),
        "{stdout}"
    );
    assert!(stdout.contains("incomplete"), "{stdout}");
    let reader = BagReader::open(&output).unwrap();
    assert_eq!(reader.mode(), ReadMode::Indexed);
    assert_eq!(reader.messages().count(), 300);
    assert_eq!(
        mcap::MessageStream::new(&std::fs::read(&output).unwrap())
            .unwrap()
            .count(),
        300
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn errors_are_one_line_and_exit_status_2() {
    let dir = temp_dir("err");
    let junk = dir.join("junk.mcap");
    std::fs::write(&junk, b"this is not an mcap file").unwrap();
    let cases: Vec<(Vec<std::ffi::OsString>, &str)> = vec![
        (
            vec![junk.clone().into(), dir.join("out.mcap").into()],
            "not an MCAP file",
        ),
        (
            vec![dir.join("missing.mcap").into(), dir.join("out.mcap").into()],
            "missing.mcap",
        ),
        (vec![junk.clone().into(), junk.clone().into()], "overwrite"),
    ];
    for (args, needle) in cases {
        let out = hodyn().arg("recover").args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(stderr.contains(needle), "{args:?}: {stderr}");
    }
    assert_eq!(
        hodyn().arg("recover").output().unwrap().status.code(),
        Some(2),
        "usage error"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
