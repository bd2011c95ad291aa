//! What rosbag2 and rosidl derive from a set of message definitions:
//! - the `ros2msg` schema text rosbag2 stores in MCAP (its `LocalMessageDefinitionSource`
//!   algorithm: the type's own text, then each dependency not yet seen, depth first, in sorted
//!   order of the names as written, each preceded by `"\n" + 80 '=' + "\nMSG: <name>\n"`);
//! - the REP-2016 RIHS01 type hash (rosidl_generator_type_description: sha256 over the
//!   canonical JSON of the type description without default values, `json.dumps` with
//!   separators `", "` / `": "`, referenced types sorted by name).

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

use sha2::{Digest, Sha256};

use super::IdlError;
use super::parse::{Arity, BaseType, Field, MessageDef, TypeName};

/// Every known message definition by full type name.
pub type Registry = BTreeMap<TypeName, MessageDef>;

/// Looks up a nested field's definition, naming the referrer when missing.
fn lookup<'r>(
    registry: &'r Registry,
    name: &TypeName,
    referrer: &str,
) -> Result<&'r MessageDef, IdlError> {
    registry.get(name).ok_or_else(|| IdlError::UnknownType {
        referrer: referrer.to_owned(),
        name: name.to_string(),
    })
}

/// Nested dependencies of one definition as written (same-package names get the package
/// prefix, as rosbag2 does), sorted and de-duplicated.
fn written_dependencies(def: &MessageDef) -> BTreeSet<(String, TypeName)> {
    def.fields
        .iter()
        .filter_map(|field| match &field.base {
            BaseType::Nested {
                as_written,
                resolved,
            } => {
                let written = if as_written.contains('/') {
                    as_written.clone()
                } else {
                    format!("{}/{}", def.type_name.package, as_written)
                };
                Some((written, resolved.clone()))
            }
            BaseType::Primitive(_) => None,
        })
        .collect()
}

/// The rosbag2 `ros2msg` schema text of `root`.
pub fn schema_text(registry: &Registry, root: &TypeName) -> Result<String, IdlError> {
    fn append(
        registry: &Registry,
        def: &MessageDef,
        seen: &mut BTreeSet<String>,
        out: &mut String,
        depth: usize,
    ) -> Result<(), IdlError> {
        if depth > 50 {
            return Err(IdlError::TooDeep {
                origin: def.origin.clone(),
            });
        }
        out.push_str(&def.text);
        for (written, resolved) in written_dependencies(def) {
            if seen.insert(written.clone()) {
                let dep = lookup(registry, &resolved, &def.origin)?;
                out.push('\n');
                out.push_str(&"=".repeat(80));
                out.push_str("\nMSG: ");
                out.push_str(&written);
                out.push('\n');
                append(registry, dep, seen, out, depth + 1)?;
            }
        }
        Ok(())
    }
    let def = lookup(registry, root, "schema root")?;
    let mut out = String::new();
    append(registry, def, &mut BTreeSet::new(), &mut out, 0)?;
    Ok(out)
}

fn field_type_id(field: &Field) -> u32 {
    let scalar = match &field.base {
        BaseType::Primitive(p) => u32::from(p.field_type_id()),
        BaseType::Nested { .. } => 1,
    };
    scalar
        + match field.arity {
            Arity::Single => 0,
            Arity::Fixed(_) => 48,
            Arity::Bounded(_) => 96,
            Arity::Unbounded => 144,
        }
}

/// Python `json.dumps(ensure_ascii=True)` string literal.
fn json_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 || (c as u32) > 0x7e => {
                let mut buf = [0u16; 2];
                for unit in c.encode_utf16(&mut buf) {
                    let _ = write!(out, "\\u{unit:04x}");
                }
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// One `IndividualTypeDescription` as hashed (no `default_value`).
fn individual_json(def: &MessageDef) -> String {
    let fields: Vec<String> = def
        .fields
        .iter()
        .map(|field| {
            let capacity = match field.arity {
                Arity::Fixed(n) | Arity::Bounded(n) => n,
                Arity::Single | Arity::Unbounded => 0,
            };
            let nested = match &field.base {
                BaseType::Nested { resolved, .. } => resolved.to_string(),
                BaseType::Primitive(_) => String::new(),
            };
            format!(
                "{{\"name\": {}, \"type\": {{\"type_id\": {}, \"capacity\": {}, \"string_capacity\": 0, \"nested_type_name\": {}}}}}",
                json_string(&field.name),
                field_type_id(field),
                capacity,
                json_string(&nested)
            )
        })
        .collect();
    format!(
        "{{\"type_name\": {}, \"fields\": [{}]}}",
        json_string(&def.type_name.to_string()),
        fields.join(", ")
    )
}

/// The canonical JSON that RIHS01 hashes, for `root` and its transitive references.
pub fn hashable_type_description(registry: &Registry, root: &TypeName) -> Result<String, IdlError> {
    let def = lookup(registry, root, "type description root")?;
    let mut referenced: BTreeMap<String, &MessageDef> = BTreeMap::new();
    let mut queue: Vec<&MessageDef> = vec![def];
    while let Some(current) = queue.pop() {
        for field in &current.fields {
            if let BaseType::Nested { resolved, .. } = &field.base
                && let std::collections::btree_map::Entry::Vacant(slot) =
                    referenced.entry(resolved.to_string())
            {
                let dep = lookup(registry, resolved, &current.origin)?;
                slot.insert(dep);
                queue.push(dep);
            }
        }
    }
    let refs: Vec<String> = referenced.values().map(|d| individual_json(d)).collect();
    Ok(format!(
        "{{\"type_description\": {}, \"referenced_type_descriptions\": [{}]}}",
        individual_json(def),
        refs.join(", ")
    ))
}

/// `RIHS01_<sha256 hex>` of `root`.
pub fn type_hash(registry: &Registry, root: &TypeName) -> Result<String, IdlError> {
    let json = hashable_type_description(registry, root)?;
    let digest = Sha256::digest(json.as_bytes());
    let mut out = String::from("RIHS01_");
    for byte in digest {
        let _ = write!(out, "{byte:02x}");
    }
    Ok(out)
}
