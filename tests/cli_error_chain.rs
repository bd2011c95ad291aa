//! An error is one line on stderr, `hodyn: error: a: b: c`, that says each cause once: library
//! errors either quote their cause or chain it as `source()`, never both, and `main` prints the
//! chain as it is (anyhow's `{:#}`), without filtering repeats.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod cli_support;

use cli_support::{hodyn, tmp};

fn write(name: &str, text: &str) -> String {
    let path = tmp("cli-error-chain", name);
    std::fs::write(&path, text).unwrap();
    path.to_str().unwrap().to_owned()
}

#[test]
fn errors_are_one_line_and_name_each_cause_once() {
    let out = tmp("cli-error-chain", "out.mcap");
    let out = out.to_str().unwrap();
    let bad_yaml = write("bad.yaml", "not: [valid");
    let missing_urdf = write(
        "missing-urdf.yaml",
        "/**:\n  ros__parameters:\n    robot_description_file: /nonexistent/arm.urdf\n",
    );
    let broken_urdf = write("broken.urdf", "<robot");
    let broken_urdf_config = write(
        "broken-urdf.yaml",
        &format!("/**:\n  ros__parameters:\n    robot_description_file: {broken_urdf}\n"),
    );
    let not_mcap = write("not.mcap", "hello\n");
    let input = "bags/two-tr.mcap";
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["replay", "bags/no-such.mcap", "--out", out],
            "No such file",
        ),
        (
            vec![
                "replay",
                input,
                "--config",
                "/nonexistent.yaml",
                "--out",
                out,
            ],
            "cannot read: No such file",
        ),
        (
            vec!["replay", input, "--config", &bad_yaml, "--out", out],
            "not valid YAML",
        ),
        (
            vec!["replay", input, "--config", &missing_urdf, "--out", out],
            "robot_description_file /nonexistent/arm.urdf",
        ),
        (
            vec![
                "replay",
                input,
                "--config",
                &broken_urdf_config,
                "--out",
                out,
            ],
            "URDF is not valid",
        ),
        (vec!["replay", &not_mcap, "--out", out], "not an MCAP file"),
        (
            vec!["replay", input, "--out", "/nonexistent/dir/out.mcap"],
            "No such file",
        ),
        (
            vec!["replay", input, "--out", "/dev/full"],
            "No space left on device",
        ),
        (vec!["recover", &not_mcap, out], "not an MCAP file"),
        (
            vec!["dynamics", "--urdf", &broken_urdf, "--state", "x.json"],
            "URDF is not valid",
        ),
    ];
    for (args, cause) in cases {
        let done = hodyn(&args);
        let stderr = String::from_utf8_lossy(&done.stderr);
        assert_eq!(done.status.code(), Some(2), "{args:?}: {stderr}");
        // (A replay may say what it does before it fails, e.g. "no robot model".)
        let errors: Vec<&str> = stderr
            .lines()
            .filter(|line| line.starts_with("hodyn: error: "))
            .collect();
        assert_eq!(errors.len(), 1, "{args:?}: {stderr}");
        let line = errors[0];
        assert_eq!(line.matches(cause).count(), 1, "{args:?}: {line}");
        let parts: Vec<&str> = line.split(": ").collect();
        for (i, part) in parts.iter().enumerate() {
            assert!(
                !parts[i + 1..].contains(part),
                "{args:?}: `{part}` is said twice: {line}"
            );
        }
    }
}
