//! The node on Zenoh (`--features zenoh`, docs/zenoh.md), one test binary for every suite: each
//! links the Zenoh stack once. Every router listens on 127.0.0.1 only; every session connects to
//! it alone, with multicast and gossip scouting off (the network rule, docs/testing.md). Run with
//! `--test-threads=1`: the suites start nodes and routers of their own and time what they see.
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../demo_support/mod.rs"]
mod demo_support;
#[path = "../ros_support/mod.rs"]
mod ros_support;
#[path = "../zenoh_support/mod.rs"]
mod zenoh_support;

mod demo;
mod latched;
mod live;
mod live_restart;
mod load;
mod node;
mod sim_time;
