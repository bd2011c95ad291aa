//! The generator build.rs runs (src/msgs/idl), exercised directly: grammar coverage and the
//! clear, located errors it gives for what it does not support.
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[allow(dead_code)]
#[path = "../src/msgs/idl/mod.rs"]
mod idl;

use idl::parse::{Arity, BaseType, Primitive, TypeName, parse_message, parse_service};

fn name(package: &str, ty: &str) -> TypeName {
    TypeName {
        package: package.into(),
        namespace: "msg".into(),
        name: ty.into(),
    }
}

#[test]
fn parses_the_grammar_subset() {
    let text = "# leading comment\n\nint32 A_CONSTANT=-7\nbyte B = 3  # spaced constant\n\
                float64[6] coefficients # trailing comment\nstring[] names\nSegment local\n\
                std_msgs/Header header\nbuiltin_interfaces/msg/Time stamp\n";
    let def = parse_message(name("pkg", "T"), text, "T.msg", 1).unwrap();
    let fields: Vec<_> = def
        .fields
        .iter()
        .map(|f| (f.name.as_str(), f.arity, f.base.clone()))
        .collect();
    assert_eq!(fields[0].1, Arity::Fixed(6));
    assert_eq!(fields[0].2, BaseType::Primitive(Primitive::Float64));
    assert_eq!(fields[1].1, Arity::Unbounded);
    let BaseType::Nested {
        as_written,
        resolved,
    } = &fields[2].2
    else {
        panic!()
    };
    assert_eq!(
        (as_written.as_str(), resolved.to_string()),
        ("Segment", "pkg/msg/Segment".to_string())
    );
    let BaseType::Nested { resolved, .. } = &fields[3].2 else {
        panic!()
    };
    assert_eq!(resolved.to_string(), "std_msgs/msg/Header");
    let BaseType::Nested { resolved, .. } = &fields[4].2 else {
        panic!()
    };
    assert_eq!(resolved.to_string(), "builtin_interfaces/msg/Time");
    let constants: Vec<_> = def
        .constants
        .iter()
        .map(|c| (c.name.as_str(), c.value.as_str()))
        .collect();
    assert_eq!(constants, [("A_CONSTANT", "-7"), ("B", "3")]);
    assert_eq!(def.text, text, "kept verbatim for the schema text");
}

#[test]
fn unsupported_constructs_are_errors_with_file_and_line() {
    let cases = [
        ("int32[<=3] bounded", "bounded sequence"),
        ("string<=8 bounded_string", "bounded or wide string"),
        ("float64 x 1.0", "default values"),
        ("float64[0] empty", "outside 1..=32"),
        ("float64[33] big", "outside 1..=32"),
        ("float64[x] bad", "not a number"),
        ("float64 CamelCase", "lower-case identifier"),
        ("a/b/c/d deep", "not `Type`"),
        ("lonely", "no name"),
        ("std_msgs/Header K=1", "primitive type"),
        ("string S=\"no\"", "numeric/bool scalar"),
    ];
    for (line, needle) in cases {
        let text = format!("# header comment\nint32 ok\n{line}\n");
        let err = parse_message(name("pkg", "T"), &text, "msg/T.msg", 1).unwrap_err();
        let message = err.to_string();
        assert!(message.starts_with("msg/T.msg:3: "), "{line}: {message}");
        assert!(message.contains(needle), "{line}: {message}");
    }
}

#[test]
fn services_split_at_one_separator_with_line_numbers_kept() {
    let srv = parse_service(
        "pkg",
        "S",
        "int32 a\n---\nbool ok\nfloat64[x] bad\n",
        "S.srv",
    )
    .unwrap_err();
    assert_eq!(srv.line, 4, "{srv}");
    let err = parse_service("pkg", "S", "int32 a\n", "S.srv").unwrap_err();
    assert!(err.to_string().contains("exactly one `---`"), "{err}");
    let err = parse_service("pkg", "S", "---\n---\n", "S.srv").unwrap_err();
    assert!(err.to_string().contains("found 2"), "{err}");
    let ok = parse_service("pkg", "S", "int32 a\n---\nbool ok\n", "S.srv").unwrap();
    assert_eq!(ok.request.type_name.to_string(), "pkg/srv/S_Request");
    assert_eq!(ok.response.type_name.to_string(), "pkg/srv/S_Response");
    assert_eq!(ok.request.text, "int32 a\n");
    assert_eq!(ok.response.text, "bool ok\n");
}

#[test]
fn a_missing_dependency_is_reported_with_its_referrer() {
    let def = parse_message(name("pkg", "T"), "other_pkg/Missing m\n", "msg/T.msg", 1).unwrap();
    let interfaces = idl::Interfaces {
        messages: vec![def],
        services: vec![],
    };
    let err = idl::generate(&interfaces).unwrap_err().to_string();
    assert!(
        err.contains("msg/T.msg") && err.contains("other_pkg/msg/Missing"),
        "{err}"
    );
}

#[test]
fn known_hash_of_a_message_without_dependencies() {
    // builtin_interfaces/msg/Time as rosidl hashes it (share/builtin_interfaces/msg/Time.json).
    let def = parse_message(
        name("builtin_interfaces", "Time"),
        "int32 sec\nuint32 nanosec\n",
        "Time.msg",
        1,
    )
    .unwrap();
    let interfaces = idl::Interfaces {
        messages: vec![def],
        services: vec![],
    };
    let registry = idl::registry(&interfaces);
    let json =
        idl::describe::hashable_type_description(&registry, &name("builtin_interfaces", "Time"))
            .unwrap();
    assert_eq!(
        json,
        "{\"type_description\": {\"type_name\": \"builtin_interfaces/msg/Time\", \"fields\": [\
         {\"name\": \"sec\", \"type\": {\"type_id\": 6, \"capacity\": 0, \"string_capacity\": 0, \"nested_type_name\": \"\"}}, \
         {\"name\": \"nanosec\", \"type\": {\"type_id\": 7, \"capacity\": 0, \"string_capacity\": 0, \"nested_type_name\": \"\"}}]}, \
         \"referenced_type_descriptions\": []}"
    );
    assert_eq!(
        idl::describe::type_hash(&registry, &name("builtin_interfaces", "Time")).unwrap(),
        "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197"
    );
}
