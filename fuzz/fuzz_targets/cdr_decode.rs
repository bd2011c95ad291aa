//! CDR decoding of every message type the node accepts from outside: the input topic, the
//! robot_description (std_msgs/String) and the three service requests. The first byte picks
//! the type; the rest is the payload, encapsulation header included.
//!
//! Must hold: decoding never panics; whatever decodes re-encodes, and that encoding decodes to
//! the same bytes again (a round trip the DDS peers rely on).

#![no_main]

use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::msgs::hodyn_msgs::srv::{Evaluate_Request, GetSegments_Request, Reset_Request};
use hodyn::msgs::{RosMessage, decode_cdr, encode_cdr, std_msgs};
use libfuzzer_sys::fuzz_target;

fn check<T: RosMessage>(payload: &[u8]) {
    let Ok(message) = decode_cdr::<T>(payload) else {
        return;
    };
    let encoded = match encode_cdr(&message) {
        Ok(bytes) => bytes,
        Err(e) => panic!("{}: decoded but does not encode: {e}", T::TYPE_NAME),
    };
    let again = match decode_cdr::<T>(&encoded) {
        Ok(m) => m,
        Err(e) => panic!("{}: own encoding does not decode: {e}", T::TYPE_NAME),
    };
    // Bytes, not values: NaN != NaN would make a value comparison fail on valid messages.
    let reencoded = encode_cdr(&again).expect("encoded once, encodes again");
    assert_eq!(
        encoded,
        reencoded,
        "{}: round trip changed the bytes",
        T::TYPE_NAME
    );
}

fuzz_target!(|data: &[u8]| {
    let Some((&selector, payload)) = data.split_first() else {
        return;
    };
    match selector % 5 {
        0 => check::<JointAccelerations>(payload),
        1 => check::<std_msgs::msg::String>(payload),
        2 => check::<Evaluate_Request>(payload),
        3 => check::<GetSegments_Request>(payload),
        _ => check::<Reset_Request>(payload),
    }
});
