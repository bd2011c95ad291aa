//! QoS of the node's service request readers: keep last 1, so that oversize requests cannot
//! pile up in the DDS receive path.
//!
//! RustDDS keeps up to max(64, history depth) samples of a topic in its cache, taken or not:
//! 64 requests of 80 MB each (10⁷ stamps) stayed resident. The patched RustDDS of `vendor/`
//! (vendor/PATCHES.md) drops samples over 64 KiB beyond the newest `depth` ones once they are
//! 1 s old; with depth 1 at most the newest large request stays. Small requests are still kept
//! up to 64 deep, so concurrent callers are all served.

use ros2_client::{QosProfile, qos::History};

use super::dds;

/// Service requests: reliable, volatile, keep last 1 (the outputs' [`dds::reliable_qos`]
/// otherwise).
pub fn service_request_qos() -> QosProfile {
    dds::reliable_qos().history(History::KeepLast { depth: 1 })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn request_qos_reaches_rustdds_as_reliable_keep_last_1() {
        let dds_qos: rustdds::QosPolicies = (&service_request_qos()).into();
        assert_eq!(
            dds_qos.history(),
            Some(rustdds::policy::History::KeepLast { depth: 1 })
        );
        assert!(matches!(
            dds_qos.reliability(),
            Some(rustdds::policy::Reliability::Reliable { .. })
        ));
        // No ResourceLimits: small requests keep RustDDS's default slack of 64.
        assert_eq!(dds_qos.resource_limits(), None);
    }
}
