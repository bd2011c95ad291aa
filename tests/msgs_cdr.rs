//! CDR round trips of every generated type, hand-computed byte layouts, and malformed input.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod bag_support;

use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::msg::{JointHigherDerivatives, Segment};
use hodyn::msgs::std_msgs::msg::String as StringMsg;
use hodyn::msgs::{ALL_TYPES, CdrError, RosMessage, decode_cdr, encode_cdr, encode_cdr_into};

macro_rules! roundtrip {
    ($t:ty, $value:expr) => {{
        let value: $t = $value;
        assert_ne!(
            value,
            <$t>::default(),
            "{}: sample must not be the default",
            <$t>::TYPE_NAME
        );
        let bytes = encode_cdr(&value).expect("encode");
        assert_eq!(
            &bytes[..4],
            &[0, 1, 0, 0],
            "{}: CDR_LE header",
            <$t>::TYPE_NAME
        );
        let back: $t = decode_cdr(&bytes).expect("decode");
        assert_eq!(back, value, "{}", <$t>::TYPE_NAME);
        let default_back: $t = decode_cdr(&encode_cdr(&<$t>::default()).unwrap()).unwrap();
        assert_eq!(default_back, <$t>::default());
        // Every strict prefix of the payload is rejected with an error, never a panic
        // (the decoder reads sequentially, so a prefix always runs out of bytes).
        for cut in 0..bytes.len() {
            let result: Result<$t, CdrError> = decode_cdr(&bytes[..cut]);
            // Up to 3 bytes of trailing padding are legal, so a cut that only drops the
            // alignment padding of nothing cannot happen: the last byte is always data.
            assert!(
                result.is_err(),
                "{}: prefix of {cut}/{} bytes decoded",
                <$t>::TYPE_NAME,
                bytes.len()
            );
        }
    }};
}

#[test]
fn every_type_round_trips_through_cdr_and_rejects_every_truncation() {
    let count = for_every_sample!(roundtrip);
    assert_eq!(count, bag_support::SAMPLED_TYPES);
    assert_eq!(
        ALL_TYPES.len(),
        count,
        "a generated type has no sample: update bag_support"
    );
}

#[test]
fn string_message_has_the_hand_computed_layout() {
    let bytes = encode_cdr(&StringMsg { data: "hi".into() }).unwrap();
    // header | u32 length incl. NUL = 3 | 'h' 'i' NUL
    assert_eq!(bytes, [0x00, 0x01, 0x00, 0x00, 3, 0, 0, 0, b'h', b'i', 0]);
}

#[test]
fn segment_layout_aligns_relative_to_the_end_of_the_encapsulation_header() {
    let segment = Segment {
        joint: "j".into(),
        start: Time { sec: 1, nanosec: 2 },
        duration: 0.5,
        coefficients: [1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
    };
    let mut expected = vec![0x00, 0x01, 0x00, 0x00];
    expected.extend([2, 0, 0, 0, b'j', 0]); // string "j": length 2 incl. NUL; body offset 6
    expected.extend([0, 0]); // pad to 8 for int32
    expected.extend(1i32.to_le_bytes()); // start.sec at body offset 8
    expected.extend(2u32.to_le_bytes()); // start.nanosec at 12
    expected.extend(0.5f64.to_le_bytes()); // duration at 16 (already 8-aligned)
    for c in 1..=6 {
        expected.extend((c as f64).to_le_bytes()); // float64[6]: no length prefix
    }
    assert_eq!(encode_cdr(&segment).unwrap(), expected);
}

#[test]
fn encode_into_reuses_the_buffer_and_matches_encode() {
    let msg = bag_support::joint_higher_derivatives(3);
    let mut buffer = vec![0xAA; 3];
    buffer.clear();
    encode_cdr_into(&msg, &mut buffer).unwrap();
    assert_eq!(buffer, encode_cdr(&msg).unwrap());
}

#[test]
fn big_endian_payloads_decode_per_their_header() {
    let msg = bag_support::joint_higher_derivatives(3);
    let mut big_endian = vec![0x00, 0x00, 0x00, 0x00]; // CDR_BE
    big_endian.extend(cdr_encoding::to_vec::<_, byteorder::BigEndian>(&msg).unwrap());
    assert_ne!(big_endian[4..], encode_cdr(&msg).unwrap()[4..]);
    assert_eq!(
        decode_cdr::<JointHigherDerivatives>(&big_endian).unwrap(),
        msg
    );
    // Padding to a multiple of 4 is allowed after a big-endian message as after a little one.
    let mut padded = big_endian.clone();
    padded.extend([0; 3]);
    assert_eq!(decode_cdr::<JointHigherDerivatives>(&padded).unwrap(), msg);
    padded.push(0);
    assert!(matches!(
        decode_cdr::<JointHigherDerivatives>(&padded),
        Err(CdrError::TrailingBytes { trailing: 4, .. })
    ));
}

#[test]
fn malformed_payloads_are_errors_that_name_the_type() {
    let good = encode_cdr(&bag_support::joint_higher_derivatives(1)).unwrap();
    let type_name = JointHigherDerivatives::TYPE_NAME;

    let err = decode_cdr::<JointHigherDerivatives>(&good[..2]).unwrap_err();
    assert!(matches!(err, CdrError::MissingHeader { .. }), "{err}");
    assert!(err.to_string().contains(type_name), "{err}");

    let mut parameter_list = good.clone();
    parameter_list[1] = 0x02; // PL_CDR_BE: not a plain message's encapsulation
    let err = decode_cdr::<JointHigherDerivatives>(&parameter_list).unwrap_err();
    assert!(
        matches!(err, CdrError::WrongEncapsulation { found: [0, 2], .. }),
        "{err}"
    );
    assert!(err.to_string().contains(type_name), "{err}");

    let err = decode_cdr::<JointHigherDerivatives>(&good[..good.len() - 5]).unwrap_err();
    assert!(matches!(err, CdrError::Malformed { .. }), "{err}");
    assert!(err.to_string().contains(type_name), "{err}");

    // A sequence length far beyond the payload must fail, not allocate or panic.
    let mut huge = vec![0x00, 0x01, 0x00, 0x00];
    huge.extend([0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0]); // stamp, frame_id ""(len 1)
    huge.truncate(4 + 12);
    huge.extend([0, 0, 0, 0]); // pad
    huge.extend(u32::MAX.to_le_bytes()); // name: 4 billion strings
    assert!(decode_cdr::<JointHigherDerivatives>(&huge).is_err());

    let mut trailing = good.clone();
    trailing.extend([0; 8]);
    let err = decode_cdr::<JointHigherDerivatives>(&trailing).unwrap_err();
    assert!(
        matches!(err, CdrError::TrailingBytes { trailing: 8, .. }),
        "{err}"
    );

    // Garbage of every length up to 64 bytes after a valid header: errors or values, no panic.
    let mut state = 0x2545F4914F6CDD1Du64;
    for len in 0..64 {
        let mut bytes = vec![0x00, 0x01, 0x00, 0x00];
        for _ in 0..len {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            bytes.push(state as u8);
        }
        let _ = decode_cdr::<JointHigherDerivatives>(&bytes);
        let _ = decode_cdr::<hodyn::msgs::diagnostic_msgs::msg::DiagnosticArray>(&bytes);
    }
}

#[test]
fn time_conversions_normalise_nanoseconds() {
    assert_eq!(
        Time::from_nanos(1_500_000_000),
        Time {
            sec: 1,
            nanosec: 500_000_000
        }
    );
    assert_eq!(
        Time::from_nanos(-1_700_000_000),
        Time {
            sec: -2,
            nanosec: 300_000_000
        }
    );
    assert_eq!(Time::from_nanos(-1_700_000_000).as_nanos(), -1_700_000_000);
    assert_eq!(
        Time::from_nanos(i64::MAX),
        Time {
            sec: i32::MAX,
            nanosec: 999_999_999
        }
    );
    assert_eq!(
        Time::from_nanos(i64::MIN),
        Time {
            sec: i32::MIN,
            nanosec: 0
        }
    );
}
