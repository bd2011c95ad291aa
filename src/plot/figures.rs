//! Figures as data: which panels, curves, labels and units each quantity group gets. Drawing
//! them is [`super::render`]'s job; keeping this part free of plotters makes it testable.

use std::collections::BTreeMap;

use super::data::{DERIVATIVE_ORDERS, JointData, Recording, Series, SettledSegment};

/// The unit family of a joint coordinate (from the robot model, when one is given).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointUnit {
    /// Revolute or continuous: rad, N·m.
    Angular,
    /// Prismatic: m, N.
    Linear,
}

/// The figure groups `hodyn plot` writes, each to `<file_stem>.png` (and `.svg`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Group {
    /// Position, velocity, acceleration.
    Kinematics,
    /// Jerk, snap, crackle.
    HigherDerivatives,
    /// E⁽⁰⁾ … E⁽³⁾.
    Energies,
    /// Q, Q′, Q″.
    Torques,
}

impl Group {
    pub const ALL: [Group; 4] = [
        Group::Kinematics,
        Group::HigherDerivatives,
        Group::Energies,
        Group::Torques,
    ];

    pub fn file_stem(self) -> &'static str {
        match self {
            Group::Kinematics => "kinematics",
            Group::HigherDerivatives => "higher_derivatives",
            Group::Energies => "energies",
            Group::Torques => "torques",
        }
    }

    fn title(self) -> &'static str {
        match self {
            Group::Kinematics => "positions, velocities, accelerations",
            Group::HigherDerivatives => "jerk, snap, crackle",
            Group::Energies => "acceleration energies E⁽⁰⁾…E⁽³⁾",
            Group::Torques => "efforts Q and their derivatives Q′, Q″",
        }
    }
}

/// How a curve is drawn; the legend explains each.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CurveStyle {
    /// Settled segments evaluated: solid line.
    Settled,
    /// Output messages at the lag: dashed line with markers.
    Provisional,
    /// Input acceleration samples: crosses.
    Input,
    /// A whole-robot total of provisional outputs: bold line with markers.
    Total,
    /// Per-link values: thin line in the n-th palette colour.
    Link(usize),
}

impl CurveStyle {
    pub fn legend_text(self) -> &'static str {
        match self {
            CurveStyle::Settled => "settled segments (evaluated quintic)",
            CurveStyle::Provisional => "output at the lag (provisional)",
            CurveStyle::Input => "input acceleration samples",
            CurveStyle::Total => "whole robot (output at the lag)",
            CurveStyle::Link(_) => "per link",
        }
    }
}

/// One drawn quantity; `pieces` are polylines (a gap between fits separates them).
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    pub style: CurveStyle,
    pub pieces: Vec<Series>,
    /// Shown in the panel's own legend (per-link curves).
    pub label: Option<String>,
}

/// One panel: a quantity of one joint (or of the robot) over time.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    pub caption: String,
    pub y_label: String,
    pub curves: Vec<Curve>,
    /// Knot times marked along the bottom of the panel.
    pub knots_s: Vec<f64>,
}

/// A whole figure: title, legend entries, a rows × cols grid of panels (row-major).
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    pub group: Group,
    pub title: String,
    pub subtitle: String,
    pub legend: Vec<CurveStyle>,
    pub rows: usize,
    pub cols: usize,
    pub panels: Vec<Panel>,
    pub x_end_s: f64,
}

/// Pixel size of one panel and of the figure header (title and legend).
pub const PANEL_WIDTH_PX: u32 = 520;
pub const PANEL_HEIGHT_PX: u32 = 250;
pub const HEADER_HEIGHT_PX: u32 = 70;

impl Figure {
    /// Width and height in pixels (PNG) or user units (SVG).
    pub fn size_px(&self) -> (u32, u32) {
        (
            PANEL_WIDTH_PX * self.cols as u32,
            HEADER_HEIGHT_PX + PANEL_HEIGHT_PX * self.rows as u32,
        )
    }
}

const DERIVATIVE_NAMES: [&str; DERIVATIVE_ORDERS] = [
    "position",
    "velocity",
    "acceleration",
    "jerk",
    "snap",
    "crackle",
];
const DERIVATIVE_SYMBOLS: [&str; DERIVATIVE_ORDERS] = ["q", "q′", "q″", "q‴", "q⁽⁴⁾", "q⁽⁵⁾"];
const PER_SECOND: [&str; 7] = ["", "/s", "/s²", "/s³", "/s⁴", "/s⁵", "/s⁶"];

fn coordinate_unit(unit: Option<JointUnit>) -> &'static str {
    match unit {
        Some(JointUnit::Angular) => "rad",
        Some(JointUnit::Linear) => "m",
        None => "rad or m",
    }
}

/// `base` per second^`power`, bracketing an either-or base: "(rad or m)/s²".
fn per_second(base: &str, power: usize) -> String {
    match (power, base.contains(' ')) {
        (0, _) => base.to_owned(),
        (_, true) => format!("({base}){}", PER_SECOND[power]),
        (_, false) => format!("{base}{}", PER_SECOND[power]),
    }
}

fn effort_unit(unit: Option<JointUnit>) -> &'static str {
    match unit {
        Some(JointUnit::Angular) => "N·m",
        Some(JointUnit::Linear) => "N",
        None => "N·m or N",
    }
}

/// The figures a recording supports, in [`Group::ALL`] order. `source_name` titles them.
pub fn figures(
    recording: &Recording,
    source_name: &str,
    units: &BTreeMap<String, JointUnit>,
) -> Vec<Figure> {
    let mut out = Vec::new();
    let subtitle = format!(
        "t = 0 s at stamp {}.{:09} s",
        recording.origin_ns.div_euclid(1_000_000_000),
        recording.origin_ns.rem_euclid(1_000_000_000)
    );
    let x_end_s = recording.end_s().max(1e-3);
    let base = |group: Group, rows, cols, panels: Vec<Panel>| {
        let mut legend = Vec::new();
        for panel in &panels {
            for curve in &panel.curves {
                let style = match curve.style {
                    CurveStyle::Link(_) => continue,
                    style => style,
                };
                if !legend.contains(&style) {
                    legend.push(style);
                }
            }
        }
        Figure {
            group,
            title: format!("{source_name}: {}", group.title()),
            subtitle: subtitle.clone(),
            legend,
            rows,
            cols,
            panels,
            x_end_s,
        }
    };
    if recording.has_kinematics() {
        let joints: Vec<&JointData> = recording
            .joints
            .iter()
            .filter(|j| !j.segments.is_empty() || !j.derivatives[0].is_empty())
            .collect();
        for (group, orders) in [(Group::Kinematics, 0..3), (Group::HigherDerivatives, 3..6)] {
            let mut panels = Vec::new();
            for joint in &joints {
                let unit = units.get(&joint.name).copied();
                for order in orders.clone() {
                    panels.push(derivative_panel(joint, order, unit, &recording.knots_s));
                }
            }
            out.push(base(group, joints.len(), 3, panels));
        }
    }
    if recording.has_energies() {
        let panels = (0..4).map(|order| energy_panel(recording, order)).collect();
        out.push(base(Group::Energies, 2, 2, panels));
    }
    if recording.has_torques() {
        let joints: Vec<&JointData> = recording
            .joints
            .iter()
            .filter(|j| !j.torques[0].is_empty())
            .collect();
        let mut panels = Vec::new();
        for joint in &joints {
            let unit = units.get(&joint.name).copied();
            for order in 0..3 {
                panels.push(torque_panel(joint, order, unit, &recording.knots_s));
            }
        }
        out.push(base(Group::Torques, joints.len(), 3, panels));
    }
    out
}

fn derivative_panel(
    joint: &JointData,
    order: usize,
    unit: Option<JointUnit>,
    knots_s: &[f64],
) -> Panel {
    let mut curves = Vec::new();
    if !joint.segments.is_empty() {
        curves.push(Curve {
            style: CurveStyle::Settled,
            pieces: evaluate_segments(&joint.segments, order),
            label: None,
        });
    }
    if order == 2 && !joint.input_accelerations.is_empty() {
        curves.push(Curve {
            style: CurveStyle::Input,
            pieces: vec![joint.input_accelerations.clone()],
            label: None,
        });
    }
    if !joint.derivatives[order].is_empty() {
        curves.push(Curve {
            style: CurveStyle::Provisional,
            pieces: vec![joint.derivatives[order].clone()],
            label: None,
        });
    }
    Panel {
        caption: format!("{}: {}", joint.name, DERIVATIVE_NAMES[order]),
        y_label: format!(
            "{} [{}]",
            DERIVATIVE_SYMBOLS[order],
            per_second(coordinate_unit(unit), order)
        ),
        curves,
        knots_s: knots_s.to_vec(),
    }
}

fn energy_panel(recording: &Recording, order: usize) -> Panel {
    let total: Series = recording
        .energies
        .iter()
        .map(|e| (e.time_s, e.total[order]))
        .collect();
    // A legend of more than a handful of links hides the plot: totals only then.
    let per_link = recording.link_names.len() > 1 && recording.link_names.len() <= 8;
    let mut curves = vec![Curve {
        style: CurveStyle::Total,
        pieces: vec![total],
        label: per_link.then(|| "total".to_owned()),
    }];
    if per_link {
        for (link, name) in recording.link_names.iter().enumerate() {
            let series: Series = recording
                .energies
                .iter()
                .map(|e| (e.time_s, e.per_link[link][order]))
                .filter(|(_, v)| v.is_finite())
                .collect();
            curves.push(Curve {
                style: CurveStyle::Link(link),
                pieces: vec![series],
                label: Some(name.clone()),
            });
        }
    }
    let (caption, symbol) = match order {
        0 => ("kinetic energy", "E⁽⁰⁾"),
        1 => ("first-order acceleration energy (Appell)", "E⁽¹⁾"),
        2 => ("second-order acceleration energy", "E⁽²⁾"),
        _ => ("third-order acceleration energy", "E⁽³⁾"),
    };
    Panel {
        caption: caption.to_owned(),
        y_label: format!("{symbol} [{}]", per_second("J", 2 * order)),
        curves,
        knots_s: recording.knots_s.clone(),
    }
}

fn torque_panel(
    joint: &JointData,
    order: usize,
    unit: Option<JointUnit>,
    knots_s: &[f64],
) -> Panel {
    let (name, symbol) = [
        ("effort", "Q"),
        ("effort rate", "Q′"),
        ("effort second derivative", "Q″"),
    ][order];
    Panel {
        caption: format!("{}: {name}", joint.name),
        y_label: format!("{symbol} [{}]", per_second(effort_unit(unit), order)),
        curves: vec![Curve {
            style: CurveStyle::Provisional,
            pieces: vec![joint.torques[order].clone()],
            label: None,
        }],
        knots_s: knots_s.to_vec(),
    }
}

/// The `order`-th derivative of the settled segments as polylines: each segment sampled at its
/// ends and inside (fewer samples per segment the more segments there are), a new polyline
/// wherever a segment does not start where the previous one ended (a gap between fits).
pub fn evaluate_segments(segments: &[SettledSegment], order: usize) -> Vec<Series> {
    // ~3000 points per curve in total keep files small and lines smooth at panel resolution.
    let per_segment = (3000 / segments.len().max(1)).clamp(2, 24);
    let mut pieces: Vec<Series> = Vec::new();
    let mut previous_end_s = f64::NAN;
    for segment in segments {
        // Consecutive segments share a stamp to the nanosecond: allow 1 µs of rounding.
        let continues = (segment.start_s - previous_end_s).abs() <= 1e-6;
        if !continues || pieces.is_empty() {
            pieces.push(Vec::new());
        }
        let Some(piece) = pieces.last_mut() else {
            continue;
        };
        for i in 0..per_segment {
            let tau_s = segment.duration_s * i as f64 / (per_segment - 1) as f64;
            piece.push((segment.start_s + tau_s, segment.derivative(order, tau_s)));
        }
        previous_end_s = segment.start_s + segment.duration_s;
    }
    pieces
}

#[cfg(test)]
mod tests {
    use super::*;

    fn segment(start_s: f64, duration_s: f64) -> SettledSegment {
        SettledSegment {
            start_s,
            duration_s,
            coefficients: [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
        }
    }

    #[test]
    fn a_gap_between_segments_starts_a_new_polyline() {
        let segments = [segment(0.0, 0.1), segment(0.1, 0.1), segment(0.5, 0.1)];
        let pieces = evaluate_segments(&segments, 5);
        assert_eq!(pieces.len(), 2);
        // Crackle of τ⁵ is 120 everywhere; the first piece spans both abutting segments.
        assert!(pieces.iter().flatten().all(|&(_, v)| v == 120.0));
        assert_eq!(pieces[0].first().map(|p| p.0), Some(0.0));
        assert!((pieces[0].last().map_or(0.0, |p| p.0) - 0.2).abs() < 1e-15);
        assert_eq!(pieces[1].first().map(|p| p.0), Some(0.5));
    }

    #[test]
    fn units_follow_the_joint_kind_and_order() {
        let joint = JointData {
            name: "q1".to_owned(),
            ..JointData::default()
        };
        let p = derivative_panel(&joint, 3, Some(JointUnit::Linear), &[]);
        assert_eq!(p.y_label, "q‴ [m/s³]");
        let p = derivative_panel(&joint, 1, None, &[]);
        assert_eq!(p.y_label, "q′ [(rad or m)/s]");
        let p = torque_panel(&joint, 2, Some(JointUnit::Angular), &[]);
        assert_eq!(p.y_label, "Q″ [N·m/s²]");
    }
}
