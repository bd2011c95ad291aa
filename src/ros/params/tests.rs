use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces::{
    DescribeParametersRequest, GetParametersRequest, ListParametersRequest, SetParametersRequest,
};

use super::*;

fn set_request(name: &str, value: ParameterValue) -> SetParametersRequest {
    SetParametersRequest {
        parameter: vec![raw::Parameter {
            name: name.into(),
            value: to_raw(Some(&value)),
        }],
    }
}

#[test]
fn read_only_refused_with_reason_runtime_accepted() {
    let (mut set, _) = ParameterSet::new(&[]).expect("defaults");
    let (resp, changes) = set.handle_set(set_request(
        "spline.lag_samples",
        ParameterValue::Integer(3),
    ));
    assert!(!resp.results[0].successful);
    assert!(
        resp.results[0].reason.contains("read-only"),
        "{:?}",
        resp.results
    );
    assert!(changes.is_empty());

    let (resp, changes) =
        set.handle_set(set_request("input.max_gap", ParameterValue::Double(0.25)));
    assert!(resp.results[0].successful, "{:?}", resp.results);
    assert_eq!(changes.len(), 1);
    assert_eq!(
        set.get("input.max_gap"),
        Some(&ParameterValue::Double(0.25))
    );

    // Invalid value: refused, old value kept.
    let (resp, _) = set.handle_set(set_request("input.max_gap", ParameterValue::Double(-1.0)));
    assert!(!resp.results[0].successful);
    assert!(
        resp.results[0].reason.contains("input.max_gap"),
        "{:?}",
        resp.results
    );
    assert_eq!(
        set.get("input.max_gap"),
        Some(&ParameterValue::Double(0.25))
    );

    // Wrong type.
    let (resp, _) = set.handle_set(set_request(
        "input.max_gap",
        ParameterValue::String("x".into()),
    ));
    assert!(!resp.results[0].successful);
}

#[test]
fn list_describe_and_unknown() {
    let (set, _) = ParameterSet::new(&[("spline.lag_samples".into(), ParameterValue::Integer(2))])
        .expect("valid");
    let all = set.handle_list(&ListParametersRequest {
        prefixes: vec![],
        depth: 0,
    });
    for p in config::PARAMETERS {
        assert!(all.result.names.iter().any(|n| n == p.name), "{}", p.name);
    }
    assert!(all.result.names.iter().any(|n| n == "use_sim_time"));
    let spline = set.handle_list(&ListParametersRequest {
        prefixes: vec!["spline".into()],
        depth: 1,
    });
    assert!(spline.result.names.iter().all(|n| n.starts_with("spline.")));
    assert!(spline.result.names.len() >= 5);
    let d = set.handle_describe(&DescribeParametersRequest {
        names: vec!["input.max_gap".into(), "joints".into(), "nope".into()],
    });
    assert!(!d.values[0].read_only);
    assert!(d.values[1].read_only);
    assert_eq!(d.values[2].r#type, raw::ParameterType::NOT_SET);
    let g = set.handle_get(&GetParametersRequest {
        names: vec!["spline.lag_samples".into()],
    });
    assert_eq!(g.values[0].int_value, 2);
    assert!(ParameterSet::new(&[("bogus".into(), ParameterValue::Bool(true))]).is_err());
}

#[test]
fn cpu_affinity_accepts_lists_and_one_cpu_and_names_bad_values() {
    let cpus = |value: ParameterValue| {
        ParameterSet::new(&[("cpu_affinity".into(), value)]).map(|(set, _)| set.cpu_affinity())
    };
    assert_eq!(ParameterSet::new(&[]).unwrap().0.cpu_affinity(), Ok(vec![]));
    assert_eq!(
        cpus(ParameterValue::IntegerArray(vec![1, 3])).unwrap(),
        Ok(vec![1, 3])
    );
    assert_eq!(cpus(ParameterValue::Integer(2)).unwrap(), Ok(vec![2]));
    assert_eq!(
        cpus(ParameterValue::StringArray(vec![])).unwrap(),
        Ok(vec![])
    );
    for bad in [
        ParameterValue::IntegerArray(vec![0, -1]),
        ParameterValue::IntegerArray(vec![1024]),
        ParameterValue::String("0-1".into()),
    ] {
        let err = cpus(bad.clone()).map(|_| ()).unwrap_err();
        assert_eq!(err.name, "cpu_affinity", "{bad:?}: {err}");
    }
}
