//! The message generator run by `build.rs` (compiled there via `#[path]`, not part of the
//! library): parses the interface files, computes schema texts and RIHS01 hashes, and emits the
//! Rust types included by `src/msgs/mod.rs`.

pub mod describe;
pub mod parse;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use describe::Registry;
use parse::{Arity, BaseType, Field, MessageDef, ParseError, ServiceDef, TypeName};

/// Why the interface files could not be turned into Rust types.
#[derive(Debug, thiserror::Error)]
pub enum IdlError {
    #[error("cannot read {}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: no file name", path.display())]
    NoFileName { path: PathBuf },
    #[error(transparent)]
    Parse(#[from] ParseError),
    #[error("{referrer}: unknown message type {name} (not in msg/ nor vendored)")]
    UnknownType { referrer: String, name: String },
    #[error("{origin}: dependency recursion too deep")]
    TooDeep { origin: String },
}

/// One interface file on disk.
pub struct Source {
    pub package: String,
    pub path: PathBuf,
}

/// What was loaded: messages (own and vendored), services.
pub struct Interfaces {
    pub messages: Vec<MessageDef>,
    pub services: Vec<ServiceDef>,
}

fn read(path: &Path) -> Result<String, IdlError> {
    std::fs::read_to_string(path).map_err(|source| IdlError::Read {
        path: path.to_owned(),
        source,
    })
}

fn stem(path: &Path) -> Result<String, IdlError> {
    path.file_stem()
        .and_then(|s| s.to_str())
        .map(str::to_string)
        .ok_or_else(|| IdlError::NoFileName {
            path: path.to_owned(),
        })
}

/// Parses every `.msg` and `.srv` source.
pub fn load(messages: &[Source], services: &[Source]) -> Result<Interfaces, IdlError> {
    let mut out = Interfaces {
        messages: Vec::new(),
        services: Vec::new(),
    };
    for source in messages {
        let text = read(&source.path)?;
        let type_name = TypeName {
            package: source.package.clone(),
            namespace: "msg".into(),
            name: stem(&source.path)?,
        };
        let origin = source.path.display().to_string();
        out.messages
            .push(parse::parse_message(type_name, &text, &origin, 1)?);
    }
    for source in services {
        let text = read(&source.path)?;
        let origin = source.path.display().to_string();
        out.services.push(parse::parse_service(
            &source.package,
            &stem(&source.path)?,
            &text,
            &origin,
        )?);
    }
    Ok(out)
}

fn nested(type_name: &TypeName, arity: Arity, field: &str) -> Field {
    Field {
        name: field.to_string(),
        base: BaseType::Nested {
            as_written: type_name.to_string(),
            resolved: type_name.clone(),
        },
        arity,
        type_text: type_name.to_string(),
    }
}

/// The registry used for schema texts and hashes: all messages, service parts, and the
/// synthesised service (`pkg/srv/Name`) and event (`pkg/srv/Name_Event`) descriptions rosidl
/// hashes for services.
pub fn registry(interfaces: &Interfaces) -> Registry {
    let mut registry = Registry::new();
    for def in &interfaces.messages {
        registry.insert(def.type_name.clone(), def.clone());
    }
    let event_info = TypeName {
        package: "service_msgs".into(),
        namespace: "msg".into(),
        name: "ServiceEventInfo".into(),
    };
    for srv in &interfaces.services {
        let event_name = TypeName {
            name: format!("{}_Event", srv.type_name.name),
            ..srv.type_name.clone()
        };
        let event = MessageDef {
            type_name: event_name.clone(),
            fields: vec![
                nested(&event_info, Arity::Single, "info"),
                nested(&srv.request.type_name, Arity::Bounded(1), "request"),
                nested(&srv.response.type_name, Arity::Bounded(1), "response"),
            ],
            constants: Vec::new(),
            text: String::new(),
            origin: srv.origin.clone(),
        };
        let service = MessageDef {
            type_name: srv.type_name.clone(),
            fields: vec![
                nested(&srv.request.type_name, Arity::Single, "request_message"),
                nested(&srv.response.type_name, Arity::Single, "response_message"),
                nested(&event_name, Arity::Single, "event_message"),
            ],
            constants: Vec::new(),
            text: String::new(),
            origin: srv.origin.clone(),
        };
        registry.insert(srv.request.type_name.clone(), srv.request.clone());
        registry.insert(srv.response.type_name.clone(), srv.response.clone());
        registry.insert(event_name, event);
        registry.insert(srv.type_name.clone(), service);
    }
    registry
}

const RUST_KEYWORDS: &[&str] = &[
    "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn", "for",
    "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return",
    "self", "static", "struct", "super", "trait", "true", "type", "unsafe", "use", "where",
    "while", "async", "await", "dyn", "abstract", "become", "box", "do", "final", "macro",
    "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "gen",
];

fn rust_ident(name: &str) -> String {
    if RUST_KEYWORDS.contains(&name) {
        format!("r#{name}")
    } else {
        name.to_string()
    }
}

fn rust_path(t: &TypeName) -> String {
    format!("crate::msgs::{}::{}::{}", t.package, t.namespace, t.name)
}

fn rust_field_type(field: &Field) -> String {
    let base = match &field.base {
        BaseType::Primitive(p) => p.rust_type().to_string(),
        BaseType::Nested { resolved, .. } => rust_path(resolved),
    };
    match field.arity {
        Arity::Single => base,
        Arity::Fixed(n) => format!("[{base}; {n}]"),
        Arity::Unbounded | Arity::Bounded(_) => format!("::std::vec::Vec<{base}>"),
    }
}

fn doc_comment(text: &str, indent: &str, out: &mut String) {
    // The leading comment block of the definition becomes the type's doc comment, verbatim
    // (it is not Markdown).
    let comments: Vec<&str> = text
        .lines()
        .map_while(|line| line.trim_start().strip_prefix('#'))
        .collect();
    if comments.is_empty() {
        return;
    }
    let _ = writeln!(out, "{indent}/// ```text");
    for comment in comments {
        let _ = writeln!(
            out,
            "{indent}/// {}",
            comment.strip_prefix(' ').unwrap_or(comment)
        );
    }
    let _ = writeln!(out, "{indent}/// ```");
}

fn emit_message(def: &MessageDef, registry: &Registry, out: &mut String) -> Result<(), IdlError> {
    let ind = "        ";
    let schema = describe::schema_text(registry, &def.type_name)?;
    let hash = describe::type_hash(registry, &def.type_name)?;
    doc_comment(&def.text, ind, out);
    let _ = writeln!(
        out,
        "{ind}///\n{ind}/// `{}`, generated from `{}`.",
        def.type_name,
        def.origin.replace('\\', "/")
    );
    let _ = writeln!(out, "{ind}#[allow(non_camel_case_types)]");
    let _ = writeln!(
        out,
        "{ind}#[derive(Debug, Clone, PartialEq, Default, ::serde::Serialize, ::serde::Deserialize)]"
    );
    let _ = writeln!(out, "{ind}pub struct {} {{", def.type_name.name);
    for field in &def.fields {
        let _ = writeln!(out, "{ind}    /// `{} {}`", field.type_text, field.name);
        let _ = writeln!(
            out,
            "{ind}    pub {}: {},",
            rust_ident(&field.name),
            rust_field_type(field)
        );
    }
    let _ = writeln!(out, "{ind}}}");
    if !def.constants.is_empty() {
        let _ = writeln!(out, "{ind}impl {} {{", def.type_name.name);
        for c in &def.constants {
            let _ = writeln!(
                out,
                "{ind}    pub const {}: {} = {};",
                c.name,
                c.primitive.rust_type(),
                c.value
            );
        }
        let _ = writeln!(out, "{ind}}}");
    }
    let fields: Vec<String> = def
        .fields
        .iter()
        .map(|f| {
            format!(
                "crate::msgs::FieldInfo {{ name: {:?}, ros_type: {:?} }}",
                f.name, f.type_text
            )
        })
        .collect();
    let _ = writeln!(
        out,
        "{ind}impl crate::msgs::RosMessage for {} {{",
        def.type_name.name
    );
    let _ = writeln!(
        out,
        "{ind}    const TYPE_NAME: &'static str = {:?};",
        def.type_name.to_string()
    );
    let _ = writeln!(
        out,
        "{ind}    const SCHEMA_TEXT: &'static str = {schema:?};"
    );
    let _ = writeln!(out, "{ind}    const TYPE_HASH: &'static str = {hash:?};");
    let _ = writeln!(
        out,
        "{ind}    const FIELDS: &'static [crate::msgs::FieldInfo] = &[{}];",
        fields.join(", ")
    );
    let _ = writeln!(out, "{ind}}}");
    Ok(())
}

fn emit_service(srv: &ServiceDef, registry: &Registry, out: &mut String) -> Result<(), IdlError> {
    let ind = "        ";
    emit_message(&srv.request, registry, out)?;
    emit_message(&srv.response, registry, out)?;
    let hash = describe::type_hash(registry, &srv.type_name)?;
    let event = TypeName {
        name: format!("{}_Event", srv.type_name.name),
        ..srv.type_name.clone()
    };
    let event_hash = describe::type_hash(registry, &event)?;
    let name = &srv.type_name.name;
    doc_comment(&srv.request.text, ind, out);
    let _ = writeln!(
        out,
        "{ind}///\n{ind}/// Service `{}`, generated from `{}`.",
        srv.type_name,
        srv.origin.replace('\\', "/")
    );
    let _ = writeln!(
        out,
        "{ind}#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]"
    );
    let _ = writeln!(out, "{ind}pub struct {name};");
    let _ = writeln!(out, "{ind}impl crate::msgs::RosService for {name} {{");
    let _ = writeln!(out, "{ind}    type Request = {name}_Request;");
    let _ = writeln!(out, "{ind}    type Response = {name}_Response;");
    let _ = writeln!(
        out,
        "{ind}    const TYPE_NAME: &'static str = {:?};",
        srv.type_name.to_string()
    );
    let _ = writeln!(out, "{ind}    const TYPE_HASH: &'static str = {hash:?};");
    let _ = writeln!(
        out,
        "{ind}    const EVENT_TYPE_HASH: &'static str = {event_hash:?};"
    );
    let _ = writeln!(out, "{ind}}}");
    Ok(())
}

/// Generates the Rust source of every type: `pub mod <pkg> { pub mod msg {..} pub mod srv {..} }`.
pub fn generate(interfaces: &Interfaces) -> Result<String, IdlError> {
    let registry = registry(interfaces);
    let mut packages: std::collections::BTreeMap<&str, (String, String)> = Default::default();
    for def in &interfaces.messages {
        let entry = packages.entry(&def.type_name.package).or_default();
        emit_message(def, &registry, &mut entry.0)?;
    }
    for srv in &interfaces.services {
        let entry = packages.entry(&srv.type_name.package).or_default();
        emit_service(srv, &registry, &mut entry.1)?;
    }
    let mut out =
        String::from("// @generated by build.rs from msg/ and src/msgs/ros/: do not edit.\n");
    let mut all = Vec::new();
    for (package, (msgs, srvs)) in &packages {
        let _ = writeln!(
            out,
            "/// Interfaces of the ROS package `{package}`.\npub mod {package} {{"
        );
        if !msgs.is_empty() {
            let _ = writeln!(
                out,
                "    /// Messages of `{package}`.\n    pub mod msg {{\n{msgs}    }}"
            );
        }
        if !srvs.is_empty() {
            let _ = writeln!(
                out,
                "    /// Services of `{package}` (request/response types named as in rosidl C++).\n    pub mod srv {{\n{srvs}    }}"
            );
        }
        let _ = writeln!(out, "}}");
    }
    for def in &interfaces.messages {
        all.push(def.type_name.clone());
    }
    for srv in &interfaces.services {
        all.push(srv.request.type_name.clone());
        all.push(srv.response.type_name.clone());
    }
    let entries: Vec<String> = all
        .iter()
        .map(|t| format!("    crate::msgs::TypeInfo::of::<{}>(),", rust_path(t)))
        .collect();
    let _ = writeln!(
        out,
        "/// Every generated message type (service request/response parts included).\npub static ALL_TYPES: &[crate::msgs::TypeInfo] = &[\n{}\n];",
        entries.join("\n")
    );
    Ok(out)
}
