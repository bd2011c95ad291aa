use super::*;

#[test]
fn defaults_are_valid_and_match_the_design() {
    let c = HodynConfig::default();
    assert_eq!(c.spline_lag_samples, 1);
    assert_eq!(c.spline_leading_edge, EndKind::NotAKnot);
    assert_eq!(c.spline_start, EndKind::Jerk);
    assert_eq!(c.gravity, [0.0, 0.0, -9.81]);
    assert_eq!(c.input_qos, InputQos::SensorData);
    assert_eq!(c.input_wait, InputWait::Adaptive);
    assert_eq!(c.output_rate_hz, 0.0);
}

#[test]
fn bad_values_name_the_parameter() {
    let cases: Vec<(&str, ParameterValue, &str)> = vec![
        (
            "spline.lag_samples",
            ParameterValue::Integer(-1),
            "at least 0",
        ),
        (
            "spline.start",
            ParameterValue::String("clamped".into()),
            "not one of",
        ),
        (
            "gravity",
            ParameterValue::DoubleArray(vec![0.0, 1.0]),
            "3 values",
        ),
        (
            "spline.smoothing",
            ParameterValue::String("-2".into()),
            "noise",
        ),
        (
            "input.qos",
            ParameterValue::String("best".into()),
            "sensor_data",
        ),
        (
            "input.wait",
            ParameterValue::String("busy".into()),
            "block or spin",
        ),
        ("spline.window", ParameterValue::Double(3.0), "integer"),
        ("no.such", ParameterValue::Bool(true), "unknown"),
    ];
    for (name, value, needle) in cases {
        let err = HodynConfig::from_parameters([(name, &value)]).unwrap_err();
        assert_eq!(err.name, name);
        assert!(err.to_string().contains(needle), "{name}: {err}");
    }
}

/// `spline.smoothing` accepts exactly what `hodyn fit --smoothing` accepts (one parser).
#[test]
fn smoothing_parameter_takes_the_cli_spellings() {
    let spellings = [
        ("off", true),
        ("auto", true),
        ("gcv", true),
        ("GCV", true),
        ("0.05", true),
        (" 2 ", true),
        ("lambda=0.5", true),
        ("lambda=0", true),
        ("lambda=1e-9", true),
        ("lambda=-1", false),
        ("lambda=inf", false),
        ("lambda=", false),
        ("-2", false),
        ("0", false),
        ("NaN", false),
        ("", false),
        ("smooth", false),
    ];
    for (spelling, valid) in spellings {
        let value = ParameterValue::String(spelling.into());
        let from_parameter = HodynConfig::from_parameters([("spline.smoothing", &value)]);
        let from_cli = spelling.parse::<Smoothing>();
        assert_eq!(from_cli.is_ok(), valid, "`{spelling}` on the command line");
        assert_eq!(
            from_parameter.is_ok(),
            valid,
            "`{spelling}` as spline.smoothing: {:?}",
            from_parameter.err()
        );
        if let Err(err) = from_parameter {
            assert_eq!(err.name, "spline.smoothing");
            let cli_message = from_cli.unwrap_err().to_string();
            assert!(err.to_string().contains(&cli_message), "{err}");
        }
    }
    let lambda = ParameterValue::String("lambda=0.5".into());
    let config = HodynConfig::from_parameters([("spline.smoothing", &lambda)]).unwrap();
    assert_eq!(
        config.spline_smoothing.parse::<Smoothing>().unwrap(),
        Smoothing::Lambda(0.5)
    );
}

#[test]
fn initial_state_must_match_joints() {
    let joints = ParameterValue::StringArray(vec!["a".into(), "b".into()]);
    let position = ParameterValue::DoubleArray(vec![1.0]);
    let err = HodynConfig::from_parameters([("joints", &joints), ("initial.position", &position)])
        .unwrap_err();
    assert_eq!(err.name, "initial.position");
}
