//! A router for `hodyn demo` on Zenoh. rmw_zenoh's sessions find each other through a router
//! (docs/zenoh.md); a newcomer running the demo has none, so when nothing answers on the
//! endpoint the session config connects to, and that endpoint is on loopback, the demo starts
//! one inside its own process.

use std::net::IpAddr;

use zenoh::Wait;

use super::error::NodeError;
use super::zenoh_node::start_router;

/// The router the demo's sessions use.
pub enum DemoRouter {
    /// One already answered on this endpoint.
    Found(String),
    /// Started here, listening on this endpoint; closed when dropped.
    Started {
        endpoint: String,
        _router: zenoh::Session,
    },
}

impl DemoRouter {
    /// For the start-up line.
    pub fn describe(&self) -> String {
        match self {
            Self::Found(endpoint) => format!("the Zenoh router at {endpoint}"),
            Self::Started { endpoint, .. } => {
                format!("its own Zenoh router on {endpoint} (none answered there)")
            }
        }
    }
}

/// The first of `config`'s `connect/endpoints`, when they are a plain list.
pub fn first_connect_endpoint(config: &zenoh::Config) -> Option<String> {
    let json = config.get_json("connect/endpoints").ok()?;
    let endpoints: Vec<String> = serde_json::from_str(&json).ok()?;
    endpoints.into_iter().next()
}

/// Whether `endpoint` (`tcp/HOST:PORT`, optionally with `?metadata` or `#config`) names a
/// loopback address.
pub fn is_loopback_endpoint(endpoint: &str) -> bool {
    let address = endpoint
        .split(['?', '#'])
        .next()
        .and_then(|e| e.split_once('/'))
        .map(|(_, address)| address)
        .unwrap_or_default();
    let host = match address.rsplit_once(':') {
        Some((host, _port)) => host.trim_start_matches('[').trim_end_matches(']'),
        None => return false,
    };
    host.eq_ignore_ascii_case("localhost")
        || host.parse::<IpAddr>().is_ok_and(|ip| ip.is_loopback())
}

/// A client session config on `endpoint` alone: no listening, no scouting.
pub fn client_config(endpoint: &str) -> Result<zenoh::Config, NodeError> {
    let mut config = zenoh::Config::default();
    for (key, value) in [
        ("mode", "\"client\"".to_owned()),
        ("connect/endpoints", format!("[\"{endpoint}\"]")),
        ("scouting/multicast/enabled", "false".to_owned()),
        ("scouting/gossip/enabled", "false".to_owned()),
    ] {
        config
            .insert_json5(key, &value)
            .map_err(|e| NodeError::Create {
                what: format!("a Zenoh client config for {endpoint} ({key})"),
                message: e.to_string(),
            })?;
    }
    Ok(config)
}

/// Whether a Zenoh router answers on `endpoint`: a client session (no scouting) opens only if
/// something accepts it there, and that something must be a router.
pub fn router_answers(endpoint: &str) -> bool {
    let Ok(config) = client_config(endpoint) else {
        return false;
    };
    match zenoh::open(config).wait() {
        Ok(session) => {
            let found = session.info().routers_zid().wait().next().is_some();
            let _ = session.close().wait();
            found
        }
        Err(_) => false,
    }
}

/// The router that `config` connects to, or one started here when none answers. Only a
/// loopback endpoint is ever listened on; a config without a plain endpoint list is the
/// user's own setup and gets no router of ours (`Ok(None)`).
pub fn router_for_demo(config: &zenoh::Config) -> Result<Option<DemoRouter>, NodeError> {
    let Some(endpoint) = first_connect_endpoint(config) else {
        return Ok(None);
    };
    if router_answers(&endpoint) {
        return Ok(Some(DemoRouter::Found(endpoint)));
    }
    if !is_loopback_endpoint(&endpoint) {
        return Err(NodeError::Create {
            what: format!("the Zenoh router at {endpoint}"),
            message: "none answers, and the demo starts its own on a loopback endpoint only \
                      (start a router there, or connect to tcp/localhost:7447)"
                .into(),
        });
    }
    let router = start_router(&endpoint)?;
    Ok(Some(DemoRouter::Started {
        endpoint,
        _router: router,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loopback_endpoints_are_recognised() {
        for loopback in [
            "tcp/localhost:7447",
            "tcp/127.0.0.1:7447",
            "tcp/127.3.2.1:1",
            "tcp/[::1]:7447",
            "tcp/LOCALHOST:7447?prio=1",
            "tcp/127.0.0.1:7447#iface=lo",
        ] {
            assert!(is_loopback_endpoint(loopback), "{loopback}");
        }
        for remote in [
            "tcp/10.0.0.2:7447",
            "tcp/[2001:db8::1]:7447",
            "tcp/router.example.org:7447",
            "tcp/0.0.0.0:7447",
            "localhost:7447",
            "tcp/localhost",
        ] {
            assert!(!is_loopback_endpoint(remote), "{remote}");
        }
    }

    #[test]
    fn the_first_connect_endpoint_is_read_from_the_config() {
        let mut config = zenoh::Config::default();
        config
            .insert_json5(
                "connect/endpoints",
                "[\"tcp/127.0.0.1:17447\", \"tcp/127.0.0.1:17448\"]",
            )
            .expect("endpoints");
        assert_eq!(
            first_connect_endpoint(&config).as_deref(),
            Some("tcp/127.0.0.1:17447")
        );
        let mut config = zenoh::Config::default();
        config
            .insert_json5("connect/endpoints", "[]")
            .expect("empty");
        assert_eq!(first_connect_endpoint(&config), None);
    }
}
