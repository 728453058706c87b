//! What the bridge's network tests share: the wire a test runs on, and a network namespace of
//! its own for the tests on DDS.
//!
//! DDS finds its peers by multicast. Its nodes here are told to use 127.0.0.1 only (which on
//! Linux carries no multicast, so they find each other by unicast to the well-known ports), and
//! on top of that every DDS test runs in a new network namespace that holds nothing but
//! loopback (`unshare --net`, as an unprivileged user with `--map-root-user`): whatever DDS
//! tried, nothing could leave this machine.

#![allow(dead_code)] // Each test file uses its own part.

use std::process::Command;

use goalfilter_ros2::node::{
    DdsConfig, Node, NodeConfig, ServiceMapping, ZenohConfig, free_loopback_endpoint,
};

/// The wire a test's nodes meet on.
#[derive(Debug, Clone)]
pub(crate) enum Wire {
    /// Zenoh, through a router at this loopback endpoint.
    Zenoh(String),
    /// DDS on loopback, with this service mapping.
    Dds(ServiceMapping),
}

impl Wire {
    /// Zenoh at a free loopback port.
    pub(crate) fn zenoh() -> Self {
        Self::Zenoh(free_loopback_endpoint().unwrap())
    }

    /// A node called `name`; on Zenoh the router if `router`, else a peer of it.
    pub(crate) fn node(&self, name: &str, router: bool) -> Node {
        let cfg = match self {
            Self::Zenoh(endpoint) => NodeConfig::named(name, ZenohConfig::at(endpoint, router)),
            Self::Dds(services) => NodeConfig::named(name, DdsConfig::loopback(*services)),
        };
        Node::open(cfg).unwrap()
    }
}

/// Set in the test process that runs inside the namespace.
const INSIDE: &str = "GOALFILTER_TEST_IN_NETNS";

/// Runs `body` in a network namespace of its own that holds only loopback: this test binary
/// runs again there with only the test `name`, and this test passes when that one does.
pub(crate) fn in_loopback_namespace(name: &str, body: impl FnOnce()) {
    if std::env::var_os(INSIDE).is_some() {
        body();
        return;
    }
    let exe = std::env::current_exe().unwrap();
    let out = Command::new("unshare")
        .args(["--user", "--map-root-user", "--net", "--", "sh", "-c"])
        .arg(r#"ip link set lo up && exec "$0" "$@""#)
        .arg(&exe)
        .args([name, "--exact", "--nocapture", "--test-threads=1"])
        .env(INSIDE, "1")
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "cannot run unshare ({e}): the DDS tests run in a network namespace of their own \
                 with only loopback in it (util-linux's unshare and iproute2's ip)"
            )
        });
    let text = format!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.status.success(),
        "{name} in its own network namespace failed, or the namespace could not be made (are \
         unprivileged user namespaces allowed here? `unshare -rn true` tells):\n{text}"
    );
    assert!(
        text.contains("1 passed"),
        "{name} did not run in its namespace:\n{text}"
    );
}
