//! Figures of a hodyn recording (`hodyn plot`): PNG and SVG, Rust-native (plotters with an
//! embedded font), one figure per quantity group and one panel per joint.
//!
//! - [`data`]: the recording's hodyn messages per joint, times in seconds from the start.
//! - [`figures`]: panels, curves, labels and units as data ([`Group`] lists the figures).
//! - `render`: drawing with plotters.
//!
//! Settled vs provisional: the `segments` topic carries the quintics once they can no longer
//! change; they are drawn as solid lines, evaluated densely. The derivative, torque and energy
//! messages are evaluated at the lag, before their segments settle: dashed lines with markers.
//! Knots (the input sample times) are ticks along the bottom of each panel.

pub mod data;
pub mod figures;
mod render;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub use data::Recording;
pub use figures::{Figure, Group, JointUnit};

use crate::bag::BagError;

/// Why figures could not be made.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("{source_name}: {cause}")]
    Bag {
        source_name: String,
        cause: BagError,
    },
    #[error(
        "{source_name} holds no hodyn topic (joint_accelerations, joint_higher_derivatives, \
         segments, acceleration_energies, higher_order_torques); it has: {}; plot a file written \
         by `hodyn replay` or recorded by the live node (record.path)",
        if found.is_empty() { "no topics".to_owned() } else { found.join(", ") }
    )]
    NoHodynTopics {
        source_name: String,
        found: Vec<String>,
    },
    #[error("{path}: cannot create the output directory: {cause}")]
    OutputDir {
        path: PathBuf,
        cause: std::io::Error,
    },
    #[error("{path}: drawing the {group} figure failed: {cause}")]
    Draw {
        path: PathBuf,
        group: &'static str,
        cause: render::RenderError,
    },
    #[error("{path}: {cause}")]
    Urdf { path: PathBuf, cause: String },
}

/// Options of [`write_figures`].
#[derive(Clone, Debug, Default)]
pub struct PlotOptions {
    /// Also write an SVG next to each PNG.
    pub svg: bool,
    /// Unit family per joint name; joints not listed are labelled "rad or m" ("N·m or N").
    pub joint_units: BTreeMap<String, JointUnit>,
}

/// Joint unit families from a URDF: revolute and continuous → angular, prismatic → linear.
pub fn joint_units_from_urdf(path: &Path) -> Result<BTreeMap<String, JointUnit>, PlotError> {
    let robot = urdf_rs::read_file(path).map_err(|cause| PlotError::Urdf {
        path: path.to_owned(),
        cause: cause.to_string(),
    })?;
    let units = robot
        .joints
        .iter()
        .filter_map(|joint| {
            let unit = match joint.joint_type {
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => JointUnit::Angular,
                urdf_rs::JointType::Prismatic => JointUnit::Linear,
                _ => return None,
            };
            Some((joint.name.clone(), unit))
        })
        .collect();
    Ok(units)
}

/// Draws every figure of `recording` into `out_dir` (created if missing), PNG and optionally
/// SVG, and returns the files written. `on_figure` is called after each figure (for progress).
pub fn write_figures(
    recording: &Recording,
    source_name: &str,
    out_dir: &Path,
    options: &PlotOptions,
    on_figure: &mut dyn FnMut(&Figure),
) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(out_dir).map_err(|cause| PlotError::OutputDir {
        path: out_dir.to_owned(),
        cause,
    })?;
    let mut written = Vec::new();
    for figure in figures::figures(recording, source_name, &options.joint_units) {
        let stem = figure.group.file_stem();
        let png = out_dir.join(format!("{stem}.png"));
        render::write_png(&figure, &png).map_err(|cause| PlotError::Draw {
            path: png.clone(),
            group: stem,
            cause,
        })?;
        written.push(png);
        if options.svg {
            let svg = out_dir.join(format!("{stem}.svg"));
            render::write_svg(&figure, &svg).map_err(|cause| PlotError::Draw {
                path: svg.clone(),
                group: stem,
                cause,
            })?;
            written.push(svg);
        }
        on_figure(&figure);
    }
    Ok(written)
}
