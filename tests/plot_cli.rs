//! `hodyn plot` end to end: MCAP files written here with BagWriter from the synth truths
//! (2TR scenario: three joints), plotted by the binary; the figures are decoded and checked.
//! An input-only recording is replayed first. Bad inputs exit 2 with one line on stderr.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use hodyn::bag::BagWriter;
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::msg::{
    AccelerationEnergies, HigherOrderTorques, JointAccelerations, JointHigherDerivatives, Segment,
    SegmentArray,
};
use hodyn::msgs::sensor_msgs::msg::JointState;
use hodyn::msgs::std_msgs::msg::Header;
use hodyn::plot::figures::{HEADER_HEIGHT_PX, PANEL_HEIGHT_PX, PANEL_WIDTH_PX};
use hodyn::synth::{Scenario, Synthesis};

fn hodyn(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_hodyn"))
        .args(args)
        .output()
        .expect("run hodyn")
}

/// `hodyn plot BAG --out OUT_DIR EXTRA…`.
fn plot(bag: &Path, out_dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "plot",
        bag.to_str().expect("utf-8 path"),
        "--out",
        out_dir.to_str().expect("utf-8 path"),
    ];
    args.extend_from_slice(extra);
    hodyn(&args)
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hodyn-plot-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

fn header(stamp_ns: i64) -> Header {
    Header {
        stamp: Time::from_nanos(stamp_ns),
        frame_id: String::new(),
    }
}

/// What the synthetic recording holds besides the inputs.
#[derive(Clone, Copy, PartialEq)]
enum Content {
    InputOnly,
    SplineOnly,
    WithDynamics,
}

/// Writes a recording shaped like a replay's output: the inputs, and for each knot (emitted one
/// sample later, the lag) its derivatives (the exact ones), the settled Taylor quintic of the
/// interval before it, and made-up energies and torques derived from the truth.
fn write_recording(path: &Path, content: Content) -> Synthesis {
    let synthesis = Scenario::TwoTr.generate();
    let names = synthesis.joint_names.clone();
    let mut bag = BagWriter::create(path).expect("create bag");
    let stamps: Vec<i64> = synthesis.samples.iter().map(|s| s.stamp_ns).collect();
    for (k, sample) in synthesis.samples.iter().enumerate() {
        let log_ns = sample.stamp_ns as u64;
        let input = JointAccelerations {
            header: header(sample.stamp_ns),
            name: names.clone(),
            acceleration: sample.acceleration.clone(),
        };
        bag.write("/joint_accelerations", &input, log_ns)
            .expect("write input");
        if content == Content::InputOnly || k == 0 {
            continue;
        }
        let knot_ns = stamps[k - 1];
        let truth = synthesis.truth(knot_ns);
        let column = |order: usize| truth.iter().map(|d| d[order]).collect::<Vec<f64>>();
        let derivatives = JointHigherDerivatives {
            header: header(knot_ns),
            name: names.clone(),
            position: column(0),
            velocity: column(1),
            acceleration: column(2),
            jerk: column(3),
            snap: column(4),
            crackle: column(5),
        };
        bag.write("/joint_higher_derivatives", &derivatives, log_ns)
            .expect("write derivatives");
        let duration_s = (sample.stamp_ns - knot_ns) as f64 * 1e-9;
        let segments = SegmentArray {
            header: header(sample.stamp_ns),
            segments: names
                .iter()
                .zip(&truth)
                .map(|(joint, d)| Segment {
                    joint: joint.clone(),
                    start: Time::from_nanos(knot_ns),
                    duration: duration_s,
                    coefficients: [
                        d[0],
                        d[1],
                        d[2] / 2.0,
                        d[3] / 6.0,
                        d[4] / 24.0,
                        d[5] / 120.0,
                    ],
                })
                .collect(),
        };
        bag.write("/segments", &segments, log_ns)
            .expect("write segments");
        if content == Content::SplineOnly {
            continue;
        }
        // Unit masses moving with the joint coordinates: E⁽ᵖ⁾ = ½ Σ (q⁽ᵖ⁺¹⁾)².
        let energy = |order: usize| truth.iter().map(|d| 0.5 * d[order + 1].powi(2)).collect();
        let per_link: [Vec<f64>; 4] = [energy(0), energy(1), energy(2), energy(3)];
        let energies = AccelerationEnergies {
            header: header(knot_ns),
            kinetic: per_link[0].iter().sum(),
            first_order: per_link[1].iter().sum(),
            second_order: per_link[2].iter().sum(),
            third_order: per_link[3].iter().sum(),
            link_name: vec!["link_x".into(), "link_z".into(), "link_r".into()],
            kinetic_per_link: per_link[0].clone(),
            first_order_per_link: per_link[1].clone(),
            second_order_per_link: per_link[2].clone(),
            third_order_per_link: per_link[3].clone(),
        };
        bag.write("/acceleration_energies", &energies, log_ns)
            .expect("write energies");
        let torques = HigherOrderTorques {
            header: header(knot_ns),
            name: names.clone(),
            effort: column(2),
            effort_first_derivative: column(3),
            effort_second_derivative: column(4),
        };
        bag.write("/higher_order_torques", &torques, log_ns)
            .expect("write torques");
    }
    bag.finish().expect("finish bag");
    synthesis
}

/// A decoded PNG: size and RGB rows.
struct Png {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Png {
    fn read(path: &Path) -> Png {
        let file = std::fs::File::open(path).expect("open png");
        let mut reader = png::Decoder::new(file).read_info().expect("png header");
        let mut buf = vec![0; reader.output_buffer_size()];
        // Decoding every row checks the zlib stream and chunk CRCs, not only the header.
        let info = reader.next_frame(&mut buf).expect("png data");
        assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
        assert_eq!(info.bit_depth, png::BitDepth::Eight, "{}", path.display());
        buf.truncate(info.buffer_size());
        Png {
            width: info.width,
            height: info.height,
            rgb: buf,
        }
    }

    /// Pixels of exactly `colour` inside the panel at (row, col).
    fn count_in_panel(&self, row: u32, col: u32, colour: [u8; 3]) -> usize {
        let (x0, y0) = (
            col * PANEL_WIDTH_PX,
            HEADER_HEIGHT_PX + row * PANEL_HEIGHT_PX,
        );
        let mut count = 0;
        for y in y0..y0 + PANEL_HEIGHT_PX {
            for x in x0..x0 + PANEL_WIDTH_PX {
                let i = 3 * (y * self.width + x) as usize;
                if self.rgb[i..i + 3] == colour {
                    count += 1;
                }
            }
        }
        count
    }
}

/// Width and height attributes of an SVG's root element.
fn svg_size(path: &Path) -> (u32, u32) {
    let text = std::fs::read_to_string(path).expect("read svg");
    let mut reader = quick_xml::Reader::from_str(&text);
    loop {
        match reader.read_event().expect("well-formed svg") {
            quick_xml::events::Event::Start(e) | quick_xml::events::Event::Empty(e) => {
                assert_eq!(
                    e.name().into_inner(),
                    "svg",
                    "root element of {}",
                    path.display()
                );
                let attr = |name: &str| -> u32 {
                    let a = e
                        .try_get_attribute(name)
                        .expect("attribute")
                        .unwrap_or_else(|| panic!("svg without {name}"));
                    a.value.parse().expect("numeric size")
                };
                let size = (attr("width"), attr("height"));
                // The rest must parse too (a truncated SVG fails here).
                while reader.read_event().expect("well-formed svg") != quick_xml::events::Event::Eof
                {
                }
                return size;
            }
            quick_xml::events::Event::Eof => panic!("{}: no svg element", path.display()),
            _ => {}
        }
    }
}

/// The colours render.rs draws settled and provisional curves with.
const SETTLED: [u8; 3] = [31, 119, 180];
const PROVISIONAL: [u8; 3] = [230, 110, 0];

fn expected_size(rows: u32, cols: u32) -> (u32, u32) {
    (
        cols * PANEL_WIDTH_PX,
        HEADER_HEIGHT_PX + rows * PANEL_HEIGHT_PX,
    )
}

#[test]
fn full_recording_gives_four_figures_in_png_and_svg() {
    let dir = scratch("full");
    let bag = dir.join("two-tr.out.mcap");
    write_recording(&bag, Content::WithDynamics);
    let out_dir = dir.join("figures");
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/two_tr.urdf");
    let out = plot(&bag, &out_dir, &["--svg", "--urdf", urdf]);
    assert!(
        out.status.success(),
        "plot failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let listed: Vec<String> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(str::to_owned)
        .collect();
    // Three joints: one row each, three orders per row; energies are 2 × 2.
    let expected = [
        ("kinematics", expected_size(3, 3)),
        ("higher_derivatives", expected_size(3, 3)),
        ("energies", expected_size(2, 2)),
        ("torques", expected_size(3, 3)),
    ];
    assert_eq!(listed.len(), 2 * expected.len(), "stdout: {listed:?}");
    for (stem, (width, height)) in expected {
        let png_path = out_dir.join(format!("{stem}.png"));
        let svg_path = out_dir.join(format!("{stem}.svg"));
        assert!(
            listed.contains(&png_path.display().to_string()),
            "{stem}.png not listed"
        );
        assert!(
            listed.contains(&svg_path.display().to_string()),
            "{stem}.svg not listed"
        );
        let png = Png::read(&png_path);
        assert_eq!((png.width, png.height), (width, height), "{stem}.png size");
        assert_eq!(svg_size(&svg_path), (width, height), "{stem}.svg size");
        if stem == "kinematics" || stem == "higher_derivatives" {
            // Every panel shows both the settled curve and the provisional outputs.
            for row in 0..3 {
                for col in 0..3 {
                    let settled = png.count_in_panel(row, col, SETTLED);
                    let provisional = png.count_in_panel(row, col, PROVISIONAL);
                    assert!(
                        settled > 100,
                        "{stem} panel ({row},{col}): {settled} settled px"
                    );
                    assert!(
                        provisional > 100,
                        "{stem} panel ({row},{col}): {provisional} provisional px"
                    );
                }
            }
        }
    }
    // --urdf: q1 and q2 of the 2TR are prismatic, q3 revolute.
    let svg = std::fs::read_to_string(out_dir.join("kinematics.svg")).expect("svg");
    assert!(svg.contains("q″ [m/s²]"), "prismatic unit missing");
    assert!(svg.contains("q″ [rad/s²]"), "revolute unit missing");
    let svg = std::fs::read_to_string(out_dir.join("torques.svg")).expect("svg");
    assert!(
        svg.contains("Q′ [N/s]") && svg.contains("Q′ [N·m/s]"),
        "effort units"
    );
    let svg = std::fs::read_to_string(out_dir.join("energies.svg")).expect("svg");
    assert!(svg.contains("E⁽³⁾ [J/s⁶]"), "energy unit");
    assert!(svg.contains("link_r"), "per-link legend");
}

#[test]
fn spline_only_recording_has_no_energy_or_torque_figure() {
    let dir = scratch("spline");
    let bag = dir.join("spline-only.mcap");
    write_recording(&bag, Content::SplineOnly);
    let out_dir = dir.join("figures");
    let out = plot(&bag, &out_dir, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        files_in(&out_dir),
        ["higher_derivatives.png", "kinematics.png"]
    );
    let png = Png::read(&out_dir.join("kinematics.png"));
    assert_eq!((png.width, png.height), expected_size(3, 3));
}

/// Exit status 2, nothing on stdout, exactly one line on stderr containing `needle`.
fn assert_one_line_error(out: &Output, needle: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {stderr}");
    assert!(
        out.stdout.is_empty(),
        "stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert_eq!(stderr.trim_end().lines().count(), 1, "stderr: {stderr}");
    assert!(
        stderr.contains(needle),
        "stderr {stderr:?} lacks {needle:?}"
    );
}

#[test]
fn bad_inputs_exit_2_with_one_line() {
    let dir = scratch("bad");
    let out_dir = dir.join("figures");

    let missing = dir.join("missing.mcap");
    let out = plot(&missing, &out_dir, &[]);
    assert_one_line_error(&out, "missing.mcap");

    let text = dir.join("notes.mcap");
    std::fs::write(&text, "t,j1\n0,1\n").expect("write");
    let out = plot(&text, &out_dir, &[]);
    assert_one_line_error(&out, "not an MCAP file");

    let foreign = dir.join("foreign.mcap");
    let mut bag = BagWriter::create(&foreign).expect("create");
    let state = JointState {
        name: vec!["a".into()],
        position: vec![1.0],
        ..JointState::default()
    };
    bag.write("/joint_states", &state, 1).expect("write");
    bag.finish().expect("finish");
    let out = plot(&foreign, &out_dir, &[]);
    assert_one_line_error(&out, "holds no hodyn topic");
    assert_one_line_error(&out, "/joint_states (sensor_msgs/msg/JointState)");
    assert!(!out_dir.exists(), "nothing is written for a bad input");
}

/// Sorted file names in `dir`.
fn files_in(dir: &Path) -> Vec<String> {
    let mut files: Vec<String> = std::fs::read_dir(dir)
        .expect("figures dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    files
}

#[test]
fn input_only_recording_is_replayed_then_plotted() {
    let dir = scratch("input-only");
    let bag = dir.join("inputs.mcap");
    write_recording(&bag, Content::InputOnly);
    // Without a config: replayed spline-only, so no energy or torque figure.
    let spline_dir = dir.join("spline-only");
    let out = plot(&bag, &spline_dir, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        files_in(&spline_dir),
        [
            "higher_derivatives.png",
            "inputs.replayed.mcap",
            "kinematics.png"
        ]
    );
    // With the 2TR config (its relative robot_description_file needs the repository root as
    // the working directory): the model gives energies and torques too.
    let model_dir = dir.join("with-model");
    let out = Command::new(env!("CARGO_BIN_EXE_hodyn"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["plot", bag.to_str().expect("utf-8"), "--out"])
        .arg(&model_dir)
        .args(["--config", "launch-configs/two_tr.params.yaml"])
        .output()
        .expect("run hodyn");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        files_in(&model_dir),
        [
            "energies.png",
            "higher_derivatives.png",
            "inputs.replayed.mcap",
            "kinematics.png",
            "torques.png"
        ]
    );
    let png = Png::read(&model_dir.join("torques.png"));
    assert_eq!((png.width, png.height), expected_size(3, 3));
}

/// The examples in `hodyn plot --help` run as printed (from the repository root, with --out
/// redirected to a scratch directory) and write figures.
#[test]
fn help_examples_work() {
    let out = hodyn(&["plot", "--help"]);
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout).into_owned();
    let examples: Vec<&str> = help
        .lines()
        .skip_while(|l| !l.starts_with("Examples"))
        .filter_map(|l| l.trim().strip_prefix("hodyn "))
        .collect();
    assert_eq!(examples.len(), 2, "{help}");
    for (i, example) in examples.iter().enumerate() {
        let dir = scratch(&format!("example-{i}"));
        let mut args: Vec<String> = example.split_whitespace().map(str::to_owned).collect();
        let out_at = args.iter().position(|a| a == "--out").expect("--out") + 1;
        args[out_at] = dir.display().to_string();
        let run = Command::new(env!("CARGO_BIN_EXE_hodyn"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(&args)
            .output()
            .expect("run hodyn");
        assert!(
            run.status.success(),
            "hodyn {example}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        assert!(
            dir.join("kinematics.png").exists(),
            "hodyn {example}: no kinematics.png"
        );
        assert!(
            dir.join("torques.png").exists(),
            "hodyn {example}: no torques.png"
        );
    }
}
