//! The standard parameter services (rcl_interfaces) as the node answers them: a request decoded
//! from CDR the way RustDDS decodes it (cdr-encoding, little endian after the 4-byte
//! encapsulation header), then handled by `hodyn::ros::params::ParameterSet`. The first byte
//! picks the service; several requests in a row share one ParameterSet.
//!
//! Must hold: no panic; a parameter set the services accepted always still gives a valid
//! configuration (the node applies what they accept).

#![no_main]

use hodyn::ros::params::ParameterSet;
use libfuzzer_sys::fuzz_target;
use ros2_client::rcl_interfaces::{
    DescribeParametersRequest, GetParameterTypesRequest, GetParametersRequest,
    ListParametersRequest, SetParametersRequest,
};
use serde::de::DeserializeOwned;

fn decode<T: DeserializeOwned>(payload: &[u8]) -> Option<T> {
    // CDR_LE only, as hodyn's own decoder: the node's peers send little endian.
    let body = payload.strip_prefix(&[0x00, 0x01])?.get(2..)?;
    cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(body)
        .ok()
        .map(|(value, _consumed)| value)
}

fuzz_target!(|data: &[u8]| {
    let Ok((mut set, _config)) = ParameterSet::new(&[]) else {
        panic!("the defaults make a valid parameter set");
    };
    // Requests separated by `|`, so one input carries a sequence of calls.
    for request in data.split_inclusive(|&b| b == b'|').take(16) {
        let Some((&selector, payload)) = request.split_first() else {
            continue;
        };
        let payload = payload.strip_suffix(b"|").unwrap_or(payload);
        match selector % 6 {
            0 => {
                if let Some(req) = decode::<ListParametersRequest>(payload) {
                    let _ = set.handle_list(&req);
                }
            }
            1 => {
                if let Some(req) = decode::<GetParametersRequest>(payload) {
                    let n = req.names.len();
                    assert_eq!(set.handle_get(&req).values.len(), n, "one value per name");
                }
            }
            2 => {
                if let Some(req) = decode::<GetParameterTypesRequest>(payload) {
                    let _ = set.handle_get_types(&req);
                }
            }
            3 => {
                if let Some(req) = decode::<DescribeParametersRequest>(payload) {
                    let _ = set.handle_describe(&req);
                }
            }
            4 => {
                if let Some(req) = decode::<SetParametersRequest>(payload) {
                    let n = req.parameter.len();
                    let (response, _changes) = set.handle_set(req);
                    assert_eq!(response.results.len(), n, "one result per parameter");
                }
            }
            _ => {
                if let Some(req) = decode::<SetParametersRequest>(payload) {
                    let _ = set.handle_set_atomically(req);
                }
            }
        }
        if let Err(e) = set.config() {
            panic!("the services accepted an invalid configuration: {e}");
        }
    }
});
