//! Parser for the subset of the ROS 2 `.msg` / `.srv` grammar that hodyn's interfaces and their
//! vendored dependencies use: comments, `type name`, `type[] name`, `type[N] name`, `pkg/Type`,
//! `pkg/msg/Type`, same-package `Type`, and constants `type NAME=value`.
//! Bounded strings/sequences and field default values are rejected with a clear error rather
//! than silently mis-generated.

use std::fmt;

/// A primitive ROS field type (`string` included).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Primitive {
    Bool,
    Byte,
    Char,
    Float32,
    Float64,
    Int8,
    Uint8,
    Int16,
    Uint16,
    Int32,
    Uint32,
    Int64,
    Uint64,
    String,
}

impl Primitive {
    pub fn from_msg_name(name: &str) -> Option<Self> {
        Some(match name {
            "bool" => Self::Bool,
            "byte" => Self::Byte,
            "char" => Self::Char,
            "float32" => Self::Float32,
            "float64" => Self::Float64,
            "int8" => Self::Int8,
            "uint8" => Self::Uint8,
            "int16" => Self::Int16,
            "uint16" => Self::Uint16,
            "int32" => Self::Int32,
            "uint32" => Self::Uint32,
            "int64" => Self::Int64,
            "uint64" => Self::Uint64,
            "string" => Self::String,
            _ => return None,
        })
    }

    /// The Rust type the generated code uses.
    pub fn rust_type(self) -> &'static str {
        match self {
            Self::Bool => "bool",
            Self::Byte | Self::Char | Self::Uint8 => "u8",
            Self::Float32 => "f32",
            Self::Float64 => "f64",
            Self::Int8 => "i8",
            Self::Int16 => "i16",
            Self::Uint16 => "u16",
            Self::Int32 => "i32",
            Self::Uint32 => "u32",
            Self::Int64 => "i64",
            Self::Uint64 => "u64",
            Self::String => "::std::string::String",
        }
    }

    /// `type_description_interfaces/msg/FieldType` id of the scalar type. The .msg → .idl
    /// conversion of rosidl maps `byte` to `octet` (BYTE) and `char` to `uint8`.
    pub fn field_type_id(self) -> u8 {
        match self {
            Self::Int8 => 2,
            Self::Uint8 | Self::Char => 3,
            Self::Int16 => 4,
            Self::Uint16 => 5,
            Self::Int32 => 6,
            Self::Uint32 => 7,
            Self::Int64 => 8,
            Self::Uint64 => 9,
            Self::Float32 => 10,
            Self::Float64 => 11,
            Self::Bool => 15,
            Self::Byte => 16,
            Self::String => 17,
        }
    }
}

/// A fully qualified interface type name: `pkg/namespace/Name` (namespace `msg` or `srv`).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct TypeName {
    pub package: String,
    pub namespace: String,
    pub name: String,
}

impl fmt::Display for TypeName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}/{}", self.package, self.namespace, self.name)
    }
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BaseType {
    Primitive(Primitive),
    /// A nested message; `as_written` is the spelling in the file (rosbag2 uses it verbatim
    /// in its `MSG:` delimiters), `resolved` the full name.
    Nested {
        as_written: String,
        resolved: TypeName,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arity {
    Single,
    Fixed(usize),
    Unbounded,
    /// Only produced for the synthesised service event messages (`T[<=1]`).
    Bounded(usize),
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Field {
    pub name: String,
    pub base: BaseType,
    pub arity: Arity,
    /// The type token exactly as written (`float64[6]`, `std_msgs/Header`).
    pub type_text: String,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Constant {
    pub name: String,
    pub primitive: Primitive,
    pub value: String,
}

/// One message (or service request/response part).
#[derive(Debug, Clone)]
pub struct MessageDef {
    pub type_name: TypeName,
    pub fields: Vec<Field>,
    pub constants: Vec<Constant>,
    /// Verbatim definition text (the whole .msg file, or one side of a .srv).
    pub text: String,
    /// Where it came from, for error messages and docs.
    pub origin: String,
}

#[derive(Debug, Clone)]
pub struct ServiceDef {
    pub type_name: TypeName,
    pub request: MessageDef,
    pub response: MessageDef,
    pub origin: String,
}

/// What is wrong with one line (or the separators) of an interface file.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ParseProblem {
    #[error("type `{0}` (bounded or wide string) is not supported")]
    UnsupportedString(String),
    #[error("type `{0}` is not `Type`, `pkg/Type` or `pkg/msg/Type`")]
    TypePath(String),
    #[error("type `{0}` is not a valid message type name")]
    TypeName(String),
    #[error("array type `{0}` lacks its closing `]`")]
    UnclosedArray(String),
    #[error("bounded sequence `{0}` is not supported")]
    BoundedSequence(String),
    #[error("array size in `{0}` is not a number")]
    ArraySize(String),
    #[error("fixed array size {size} in `{token}` is outside 1..=32")]
    ArraySizeRange { size: usize, token: String },
    #[error("`{0}` has a type but no name")]
    NoName(String),
    #[error("constant `{0}` must have a primitive type")]
    ConstantType(String),
    #[error("constant `{0}`: only numeric/bool scalar constants are supported")]
    ConstantKind(String),
    #[error("constant name `{0}` is not an identifier")]
    ConstantName(String),
    #[error("field `{0}`: default values are not supported")]
    DefaultValue(String),
    #[error("field name `{0}` is not a lower-case identifier")]
    FieldName(String),
    #[error("expected exactly one `---` line, found {0}")]
    Separators(usize),
}

/// A parse error naming file and line.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{origin}:{line}: {problem}")]
pub struct ParseError {
    pub origin: String,
    pub line: usize,
    pub problem: ParseProblem,
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic())
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn parse_base(token: &str, package: &str) -> Result<BaseType, ParseProblem> {
    if let Some(p) = Primitive::from_msg_name(token) {
        return Ok(BaseType::Primitive(p));
    }
    if token.starts_with("string<=") || token.starts_with("wstring") {
        return Err(ParseProblem::UnsupportedString(token.to_owned()));
    }
    let parts: Vec<&str> = token.split('/').collect();
    let (pkg, name) = match parts.as_slice() {
        [name] => (package, *name),
        [pkg, name] => (*pkg, *name),
        [pkg, "msg", name] => (*pkg, *name),
        _ => {
            return Err(ParseProblem::TypePath(token.to_owned()));
        }
    };
    if !is_identifier(pkg) || !is_identifier(name) {
        return Err(ParseProblem::TypeName(token.to_owned()));
    }
    Ok(BaseType::Nested {
        as_written: token.to_string(),
        resolved: TypeName {
            package: pkg.to_string(),
            namespace: "msg".to_string(),
            name: name.to_string(),
        },
    })
}

fn parse_type(token: &str, package: &str) -> Result<(BaseType, Arity), ParseProblem> {
    let Some(open) = token.find('[') else {
        return Ok((parse_base(token, package)?, Arity::Single));
    };
    let Some(inner) = token[open + 1..].strip_suffix(']') else {
        return Err(ParseProblem::UnclosedArray(token.to_owned()));
    };
    let base = parse_base(&token[..open], package)?;
    let arity = if inner.is_empty() {
        Arity::Unbounded
    } else if inner.starts_with("<=") {
        return Err(ParseProblem::BoundedSequence(token.to_owned()));
    } else {
        let n: usize = inner
            .parse()
            .map_err(|_| ParseProblem::ArraySize(token.to_owned()))?;
        // serde derives (De)Serialize and Default for arrays up to 32 elements only.
        if n == 0 || n > 32 {
            return Err(ParseProblem::ArraySizeRange {
                size: n,
                token: token.to_owned(),
            });
        }
        Arity::Fixed(n)
    };
    Ok((base, arity))
}

/// Parses one message definition text.
pub fn parse_message(
    type_name: TypeName,
    text: &str,
    origin: &str,
    first_line: usize,
) -> Result<MessageDef, ParseError> {
    let mut fields = Vec::new();
    let mut constants = Vec::new();
    for (index, raw_line) in text.lines().enumerate() {
        let line_no = first_line + index;
        let err = |problem: ParseProblem| ParseError {
            origin: origin.to_string(),
            line: line_no,
            problem,
        };
        let line = raw_line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let (type_token, rest) = line
            .split_once(char::is_whitespace)
            .ok_or_else(|| err(ParseProblem::NoName(line.to_owned())))?;
        let rest = rest.trim();
        if let Some((name, value)) = rest.split_once('=') {
            let name = name.trim();
            let (base, arity) = parse_type(type_token, &type_name.package).map_err(err)?;
            let BaseType::Primitive(primitive) = base else {
                return Err(err(ParseProblem::ConstantType(name.to_owned())));
            };
            if arity != Arity::Single || primitive == Primitive::String {
                return Err(err(ParseProblem::ConstantKind(name.to_owned())));
            }
            if !is_identifier(name) {
                return Err(err(ParseProblem::ConstantName(name.to_owned())));
            }
            constants.push(Constant {
                name: name.to_string(),
                primitive,
                value: value.trim().to_string(),
            });
            continue;
        }
        let mut words = rest.split_whitespace();
        let name = words.next().unwrap_or("");
        if words.next().is_some() {
            return Err(err(ParseProblem::DefaultValue(name.to_owned())));
        }
        if !is_identifier(name) || name.chars().any(|c| c.is_ascii_uppercase()) {
            return Err(err(ParseProblem::FieldName(name.to_owned())));
        }
        let (base, arity) = parse_type(type_token, &type_name.package).map_err(err)?;
        fields.push(Field {
            name: name.to_string(),
            base,
            arity,
            type_text: type_token.to_string(),
        });
    }
    Ok(MessageDef {
        type_name,
        fields,
        constants,
        text: text.to_string(),
        origin: origin.to_string(),
    })
}

/// Parses a `.srv` file into its request and response parts (`<Name>_Request`, `<Name>_Response`).
pub fn parse_service(
    package: &str,
    name: &str,
    text: &str,
    origin: &str,
) -> Result<ServiceDef, ParseError> {
    let lines: Vec<&str> = text.lines().collect();
    let separators: Vec<usize> = (0..lines.len())
        .filter(|&i| lines[i].trim() == "---")
        .collect();
    let [separator] = separators.as_slice() else {
        return Err(ParseError {
            origin: origin.to_string(),
            line: separators.get(1).map_or(lines.len(), |i| i + 1),
            problem: ParseProblem::Separators(separators.len()),
        });
    };
    let join = |part: &[&str]| part.iter().map(|l| format!("{l}\n")).collect::<String>();
    let part_name = |suffix: &str| TypeName {
        package: package.to_string(),
        namespace: "srv".to_string(),
        name: format!("{name}_{suffix}"),
    };
    let request = parse_message(part_name("Request"), &join(&lines[..*separator]), origin, 1)?;
    let response = parse_message(
        part_name("Response"),
        &join(&lines[separator + 1..]),
        origin,
        separator + 2,
    )?;
    Ok(ServiceDef {
        type_name: TypeName {
            package: package.to_string(),
            namespace: "srv".to_string(),
            name: name.to_string(),
        },
        request,
        response,
        origin: origin.to_string(),
    })
}
