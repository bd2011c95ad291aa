//! `hodyn dynamics`: efforts, their derivatives and the energies of one state (docs/interfaces.md).
//!
//! State JSON: `{"name":[…],"q":[…],"qd":[…],"qdd":[…],"qddd":[…],"qdddd":[…]}`. `name` and `q`
//! are required; a missing derivative array means zeros. `name` must list exactly the model's
//! joints, in any order (the output uses the model's order: `--joints`, or depth-first tree
//! order). Unknown fields are errors (a typo would otherwise silently mean zeros).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, anyhow, bail};
use serde::Deserialize;
use serde::ser::{SerializeMap, Serializer};

use hodyn::dynamics::{self, Data, ExternalWrench, JointDerivatives, Model, ModelConfig};

/// Arguments of `hodyn dynamics`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
Output: one JSON object on stdout: the model's joint order, the efforts Q, Q', Q'' (N·m or N, per
s, per s²) and the energies E0..E3 (J, J/s², J/s⁴, J/s⁶), total and per link.

Example (from the repository root):
  hodyn dynamics --urdf robots/two_tr.urdf --state examples/two_tr_state.json")]
pub struct DynamicsArgs {
    /// Robot description (URDF file). Geometry and meshes are ignored.
    #[arg(long)]
    pub urdf: PathBuf,
    /// State JSON: {"name":[…],"q":[…],"qd":[…],"qdd":[…],"qddd":[…],"qdddd":[…]}; name and q
    /// are required, a missing derivative means zeros; names in any order (output: model order).
    #[arg(long)]
    pub state: PathBuf,
    /// Gravity in world (root link) coordinates, m/s².
    #[arg(long, default_value = "0,0,-9.81", allow_hyphen_values = true)]
    pub gravity: String,
    /// Coordinates in order (default: every movable joint, depth-first). Unlisted movable joints
    /// are locked at 0 (or at their --lock value).
    #[arg(long)]
    pub joints: Option<String>,
    /// Joints locked at a value: name=value,... (rad or m).
    #[arg(long, allow_hyphen_values = true)]
    pub lock: Option<String>,
    /// External wrench on a link, world coordinates, force at the link frame's origin:
    /// link=fx,fy,fz,tx,ty,tz (N, N·m).
    #[arg(long, allow_hyphen_values = true)]
    pub wrench: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct State {
    name: Vec<String>,
    q: Vec<f64>,
    qd: Option<Vec<f64>>,
    qdd: Option<Vec<f64>>,
    qddd: Option<Vec<f64>>,
    qdddd: Option<Vec<f64>>,
}

fn parse_floats<const N: usize>(text: &str, what: &str) -> Result<[f64; N]> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != N {
        bail!(
            "{what}: expected {N} comma-separated numbers, got {:?}",
            text
        );
    }
    let mut out = [0.0; N];
    for (slot, part) in out.iter_mut().zip(&parts) {
        let value: f64 = part
            .parse()
            .map_err(|_| anyhow!("{what}: {part:?} is not a number"))?;
        if !value.is_finite() {
            bail!("{what}: {part:?} is not finite");
        }
        *slot = value;
    }
    Ok(out)
}

fn config_from(args: &DynamicsArgs) -> Result<ModelConfig> {
    let gravity = parse_floats::<3>(&args.gravity, "--gravity")?;
    let joints = args.joints.as_ref().map(|list| {
        list.split(',')
            .map(|s| s.trim().to_owned())
            .filter(|s| !s.is_empty())
            .collect()
    });
    let mut locked = Vec::new();
    if let Some(list) = &args.lock {
        for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (name, value) = item
                .split_once('=')
                .ok_or_else(|| anyhow!("--lock: {item:?} is not name=value"))?;
            let [value] = parse_floats::<1>(value, &format!("--lock {name}"))?;
            locked.push((name.trim().to_owned(), value));
        }
    }
    let external_wrench = match &args.wrench {
        None => None,
        Some(text) => {
            let (link, values) = text
                .split_once('=')
                .ok_or_else(|| anyhow!("--wrench: {text:?} is not link=fx,fy,fz,tx,ty,tz"))?;
            let [fx, fy, fz, tx, ty, tz] = parse_floats::<6>(values, "--wrench")?;
            Some(ExternalWrench {
                link: link.trim().to_owned(),
                force: [fx, fy, fz],
                torque: [tx, ty, tz],
            })
        }
    };
    Ok(ModelConfig {
        joints,
        locked,
        gravity,
        external_wrench,
    })
}

fn joint_list(model: &Model) -> String {
    model.joint_names().join(", ")
}

/// Arrays of the state, reordered to the model's joint order.
struct Ordered {
    fields: [Vec<f64>; 5],
}

fn order_state(state: State, model: &Model, file: &Path) -> Result<Ordered> {
    let file = file.display();
    let nq = model.nq();
    let mut position_in_state = vec![usize::MAX; nq];
    for (i, name) in state.name.iter().enumerate() {
        let j = model
            .joint_names()
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| {
                anyhow!(
                    "{file}: field \"name\": \"{name}\" is not a joint of the model ({})",
                    joint_list(model)
                )
            })?;
        if position_in_state[j] != usize::MAX {
            bail!("{file}: field \"name\": \"{name}\" appears twice");
        }
        position_in_state[j] = i;
    }
    if let Some(j) = position_in_state.iter().position(|&p| p == usize::MAX) {
        bail!(
            "{file}: field \"name\" lacks joint \"{}\" (the model has {nq} joints: {})",
            model.joint_names()[j],
            joint_list(model)
        );
    }
    let arrays = [
        ("q", Some(state.q)),
        ("qd", state.qd),
        ("qdd", state.qdd),
        ("qddd", state.qddd),
        ("qdddd", state.qdddd),
    ];
    let mut fields: [Vec<f64>; 5] = Default::default();
    for ((field, values), out) in arrays.into_iter().zip(fields.iter_mut()) {
        let values = values.unwrap_or_else(|| vec![0.0; nq]);
        if values.len() != nq {
            bail!(
                "{file}: field \"{field}\" has {} values, the model has {nq} joints ({})",
                values.len(),
                joint_list(model)
            );
        }
        if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            bail!("{file}: field \"{field}\"[{i}] is not finite ({v})");
        }
        *out = position_in_state.iter().map(|&i| values[i]).collect();
    }
    Ok(Ordered { fields })
}

struct Report<'a> {
    model: &'a Model,
    output: &'a dynamics::Output,
}

impl serde::Serialize for Report<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        struct PerLink<'a>(&'a Report<'a>);
        impl serde::Serialize for PerLink<'_> {
            fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
                let bodies = self.0.model.bodies();
                let mut map = s.serialize_map(None)?;
                for (body, e) in bodies.iter().zip(&self.0.output.energy_per_body) {
                    if body.mass > 0.0 {
                        map.serialize_entry(&body.link_name, e)?;
                    }
                }
                map.end()
            }
        }
        let mut map = serializer.serialize_map(Some(6))?;
        map.serialize_entry("name", self.model.joint_names())?;
        map.serialize_entry("effort", &self.output.effort)?;
        map.serialize_entry(
            "effort_first_derivative",
            &self.output.effort_first_derivative,
        )?;
        map.serialize_entry(
            "effort_second_derivative",
            &self.output.effort_second_derivative,
        )?;
        map.serialize_entry("energy", &self.output.energy)?;
        map.serialize_entry("energy_per_link", &PerLink(self))?;
        map.end()
    }
}

fn one_line(text: String) -> String {
    text.replace(['\n', '\r'], " ")
}

fn run_inner(args: &DynamicsArgs) -> Result<String> {
    let config = config_from(args)?;
    let urdf_text = std::fs::read_to_string(&args.urdf)
        .with_context(|| format!("cannot read URDF {}", args.urdf.display()))?;
    let model = Model::from_urdf_str(&urdf_text, &config)
        .map_err(|e| anyhow!("{}: {e}", args.urdf.display()))?;
    let state_text = std::fs::read_to_string(&args.state)
        .with_context(|| format!("cannot read state {}", args.state.display()))?;
    let state: State =
        serde_json::from_str(&state_text).map_err(|e| anyhow!("{}: {e}", args.state.display()))?;
    let ordered = order_state(state, &model, &args.state)?;
    let [q, qd, qdd, qddd, qdddd] = &ordered.fields;
    let mut data = Data::new(&model);
    let output = dynamics::evaluate(
        &model,
        &mut data,
        &JointDerivatives {
            q,
            qd,
            qdd,
            qddd,
            qdddd,
        },
    )
    .map_err(|e| anyhow!("{}: {e}", args.state.display()))?;
    Ok(serde_json::to_string(&Report {
        model: &model,
        output,
    })?)
}

/// Run `hodyn dynamics`: prints one JSON object on stdout.
pub fn run(args: DynamicsArgs) -> Result<ExitCode> {
    match run_inner(&args) {
        Ok(json) => {
            println!("{json}");
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => Err(anyhow!(one_line(format!("dynamics: {e:#}")))),
    }
}
