//! The configuration file's `[ros2]` section: which wire (Zenoh or DDS) and where the ROS 2
//! side is on it (the Zenoh endpoint, the DDS interfaces and service mapping, the domain),
//! topic and frame names, the gripper's widths, how stale a pose may be, and which `Joy` axis
//! and button is which. `demo --robot ros2` and `sim-node` both read it, so a robot
//! and goalfilter given the same file agree on every name.

use std::net::IpAddr;
use std::time::Duration;

use anyhow::{Result, bail};
use goalfilter_ros2::bridge::BridgeConfig;
use goalfilter_ros2::node::{DdsConfig, ServiceMapping, Transport, ZenohConfig};
use goalfilter_ros2::topics::Topics;
use serde::{Deserialize, Serialize};

use crate::joy_input::JoyMapping;

/// The `[ros2]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct Ros2Section {
    /// The wire: `zenoh` (`rmw_zenoh`'s, the default) or `dds` (ROS 2's default middlewares');
    /// `--transport` wins.
    pub transport: String,
    /// The Zenoh endpoint: the router to connect to (`--zenoh` wins). Default
    /// `tcp/127.0.0.1:7447`, where `rmw_zenohd` listens.
    pub zenoh: String,
    /// The ROS domain (`ROS_DOMAIN_ID`). Default 0.
    pub domain: u32,
    /// On a ROS 2 arm, an end-effector pose older than this stops the arm (in place of
    /// `safety.state_stop_after_s`, the simulator's 20 ms). Default 0.1 s.
    #[serde(rename = "pose_stop_after_s", with = "goalfilter_core::serde_secs")]
    pub pose_stop_after: Duration,
    /// With no end-effector pose for this long, commands are reported as failed. Default 0.5 s.
    #[serde(rename = "link_timeout_s", with = "goalfilter_core::serde_secs")]
    pub link_timeout: Duration,
    /// Until the first end-effector pose, commands are reported as failed only after this long
    /// (finding the arm takes longer than losing it). Default 5 s.
    #[serde(rename = "first_pose_timeout_s", with = "goalfilter_core::serde_secs")]
    pub first_pose_timeout: Duration,
    /// How long a gripper goal may wait to be accepted. Default 1 s.
    #[serde(rename = "gripper_timeout_s", with = "goalfilter_core::serde_secs")]
    pub gripper_timeout: Duration,
    /// How long an accepted gripper goal's result may take (the fingers' travel). Default 3 s.
    #[serde(
        rename = "gripper_result_timeout_s",
        with = "goalfilter_core::serde_secs"
    )]
    pub gripper_result_timeout: Duration,
    /// Closing this near an object's surface or a handle holds it. Default 0.03 m.
    pub grasp_tolerance_m: f64,
    /// Topic, action and frame names and the gripper's widths.
    pub topics: Topics,
    /// The joystick's axes and buttons.
    pub joy: JoyMapping,
    /// How DDS is used, with `transport = "dds"`.
    pub dds: DdsSection,
}

/// The `[ros2.dds]` section.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct DdsSection {
    /// The addresses of the interfaces DDS may use (discovery's multicast and the locators
    /// advertised). Empty (the default): all. `["127.0.0.1"]`: this machine only, and no
    /// multicast at all.
    pub interfaces: Vec<String>,
    /// How services match a reply to its request, as the other nodes' middleware does:
    /// `fastdds` (`rmw_fastrtps_cpp`, ROS 2's default) or `cyclonedds` (`rmw_cyclonedds_cpp`).
    pub services: String,
}

impl Default for DdsSection {
    fn default() -> Self {
        Self {
            interfaces: Vec::new(),
            services: ServiceMapping::default().name().into(),
        }
    }
}

/// The wires this build speaks, by their names in the file and on the command line.
pub(crate) const TRANSPORTS: [&str; 2] = ["zenoh", "dds"];

impl DdsSection {
    /// The DDS settings, checked.
    ///
    /// # Errors
    /// An interface that is not an IP address, or an unknown service mapping; errors name the
    /// key.
    pub(crate) fn config(&self) -> Result<DdsConfig> {
        let mut interfaces = Vec::with_capacity(self.interfaces.len());
        for (i, a) in self.interfaces.iter().enumerate() {
            match a.parse::<IpAddr>() {
                Ok(ip) => interfaces.push(ip),
                Err(_) => bail!(
                    "ros2.dds.interfaces[{i}] = {a:?}: expected an interface's IP address, \
                     e.g. \"127.0.0.1\" or \"192.168.1.20\""
                ),
            }
        }
        let Some(services) = ServiceMapping::from_name(&self.services) else {
            bail!(
                "ros2.dds.services = {:?}: expected fastdds (rmw_fastrtps_cpp, ROS 2's default) \
                 or cyclonedds (rmw_cyclonedds_cpp)",
                self.services
            );
        };
        Ok(DdsConfig {
            interfaces,
            services,
        })
    }
}

impl Default for Ros2Section {
    fn default() -> Self {
        let bridge = BridgeConfig::default();
        Self {
            transport: TRANSPORTS[0].into(),
            zenoh: crate::sim_node_cmd::ROUTER_ENDPOINT.into(),
            domain: 0,
            pose_stop_after: Duration::from_millis(100),
            link_timeout: bridge.link_timeout,
            first_pose_timeout: bridge.first_pose_timeout,
            gripper_timeout: bridge.gripper_timeout,
            gripper_result_timeout: bridge.gripper_result_timeout,
            grasp_tolerance_m: bridge.grasp_tolerance_m,
            topics: bridge.topics,
            joy: JoyMapping::default(),
            dds: DdsSection::default(),
        }
    }
}

/// The largest ROS domain id (ROS 2's documented range is 0–232).
const MAX_DOMAIN: u32 = 232;

impl Ros2Section {
    /// Checks every value; errors name the key.
    ///
    /// # Errors
    /// The first value out of range.
    pub(crate) fn validate(&self) -> Result<()> {
        check_transport("ros2.transport", &self.transport)?;
        check_endpoint("ros2.zenoh", &self.zenoh)?;
        self.dds.config()?;
        if self.domain > MAX_DOMAIN {
            bail!(
                "ros2.domain = {}: expected a ROS domain id, 0 to {MAX_DOMAIN}",
                self.domain
            );
        }
        for (key, d) in [
            ("pose_stop_after_s", self.pose_stop_after),
            ("link_timeout_s", self.link_timeout),
            ("first_pose_timeout_s", self.first_pose_timeout),
            ("gripper_timeout_s", self.gripper_timeout),
            ("gripper_result_timeout_s", self.gripper_result_timeout),
        ] {
            if d.is_zero() {
                bail!("ros2.{key} = 0: expected a positive time");
            }
        }
        if !(self.grasp_tolerance_m.is_finite() && self.grasp_tolerance_m > 0.0) {
            bail!(
                "ros2.grasp_tolerance_m = {}: expected a positive distance",
                self.grasp_tolerance_m
            );
        }
        if let Err(e) = self.topics.validate() {
            bail!("ros2.topics.{e}");
        }
        Ok(())
    }

    /// The bridge's settings.
    pub(crate) fn bridge(&self) -> BridgeConfig {
        BridgeConfig {
            topics: self.topics.clone(),
            link_timeout: self.link_timeout,
            first_pose_timeout: self.first_pose_timeout,
            gripper_timeout: self.gripper_timeout,
            gripper_result_timeout: self.gripper_result_timeout,
            grasp_tolerance_m: self.grasp_tolerance_m,
        }
    }

    /// The endpoint: `flag` if given, else the file's.
    pub(crate) fn endpoint<'a>(&'a self, flag: Option<&'a str>) -> &'a str {
        flag.unwrap_or(&self.zenoh)
    }

    /// The wire and how to reach the others on it: `--transport` (`transport_flag`) over the
    /// file's, `--zenoh` (`zenoh_flag`) over the file's endpoint; a Zenoh node is a peer of
    /// that router, or with `router` the router itself.
    ///
    /// # Errors
    /// An unknown transport, a malformed endpoint, or a Zenoh flag given with DDS.
    pub(crate) fn transport(
        &self,
        transport_flag: Option<&str>,
        zenoh_flag: Option<&str>,
        router: bool,
    ) -> Result<Transport> {
        let name = transport_flag.unwrap_or(&self.transport);
        check_transport("--transport", name)?;
        if name == "dds" {
            if zenoh_flag.is_some() || router {
                bail!(
                    "--zenoh and --zenoh-router are for the zenoh transport; DDS finds the other \
                     nodes itself (see ros2.dds.interfaces)"
                );
            }
            return Ok(Transport::Dds(self.dds.config()?));
        }
        let endpoint = self.endpoint(zenoh_flag);
        check_endpoint("--zenoh", endpoint)?;
        Ok(Transport::Zenoh(ZenohConfig::at(endpoint, router)))
    }
}

/// Says where a node of `transport` is, for the terminal.
pub(crate) fn describe(transport: &Transport, domain: u32) -> String {
    match transport {
        Transport::Zenoh(z) => {
            let at = if z.mode == "router" {
                &z.listen
            } else {
                &z.connect
            };
            format!("Zenoh {} (domain {domain})", at.join(", "))
        }
        Transport::Dds(d) => {
            let interfaces = if d.interfaces.is_empty() {
                "every interface".to_owned()
            } else {
                d.interfaces
                    .iter()
                    .map(ToString::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            format!(
                "DDS domain {domain} on {interfaces} ({} services)",
                d.services.name()
            )
        }
    }
}

fn check_transport(key: &str, name: &str) -> Result<()> {
    if TRANSPORTS.contains(&name) {
        Ok(())
    } else {
        bail!(
            "{key} = {name:?}: expected zenoh (rmw_zenoh) or dds (rmw_fastrtps_cpp, rmw_cyclonedds_cpp)"
        )
    }
}

/// This build speaks Zenoh over TCP only.
///
/// # Errors
/// When `endpoint` is not `tcp/HOST:PORT`.
pub(crate) fn check_endpoint(key: &str, endpoint: &str) -> Result<()> {
    let Some(address) = endpoint.strip_prefix("tcp/") else {
        bail!("{key} = {endpoint:?}: expected tcp/HOST:PORT (goalfilter speaks Zenoh over TCP)");
    };
    match address.rsplit_once(':') {
        Some((host, port)) if !host.is_empty() && port.parse::<u16>().is_ok() => Ok(()),
        _ => bail!("{key} = {endpoint:?}: expected tcp/HOST:PORT, e.g. tcp/127.0.0.1:7447"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::FileConfig;

    #[test]
    fn a_ros2_section_sets_names_and_the_joystick_and_is_checked() {
        let cfg = FileConfig::parse(
            "lab.toml",
            "[ros2]\nzenoh = \"tcp/192.168.1.5:7447\"\ndomain = 3\npose_stop_after_s = 0.05\n\
             [ros2.topics]\ntwist = \"/arm/servo/twist\"\nee_frame = \"panda_hand\"\n\
             ee_pose = \"/arm/ee_pose\"\n[ros2.joy]\ngripper = 2\n",
        )
        .unwrap();
        let r = &cfg.ros2;
        assert_eq!((r.domain, r.endpoint(None)), (3, "tcp/192.168.1.5:7447"));
        assert_eq!(r.endpoint(Some("tcp/127.0.0.1:1")), "tcp/127.0.0.1:1");
        assert_eq!(r.pose_stop_after, Duration::from_millis(50));
        let bridge = r.bridge();
        assert_eq!(bridge.topics.twist, "/arm/servo/twist");
        assert_eq!(bridge.topics.ee_pose.as_deref(), Some("/arm/ee_pose"));
        assert_eq!(bridge.topics.tf, "/tf", "unnamed keys keep their defaults");
        assert_eq!(r.joy.gripper, 2);
        assert_eq!(r.joy.quit, JoyMapping::default().quit);
        for (text, expected) in [
            ("[ros2]\nzenoh = \"udp/127.0.0.1:7447\"\n", "ros2.zenoh"),
            (
                "[ros2]\nzenoh = \"tcp/127.0.0.1\"\n",
                "expected tcp/HOST:PORT",
            ),
            ("[ros2]\ndomain = 300\n", "ros2.domain = 300"),
            ("[ros2]\nlink_timeout_s = 0\n", "ros2.link_timeout_s = 0"),
            ("[ros2.topics]\ntwist = \"/servo/*\"\n", "ros2.topics.twist"),
            (
                "[ros2.topics]\nbase_frame = \"\"\n",
                "ros2.topics.base_frame",
            ),
            ("[ros2.topics]\nmax_effort_n = -1.0\n", "max_effort_n = -1"),
            ("[ros2.joy]\nstart = 7\n", "unknown field `start`"),
            ("[ros2]\ntransport = \"udp\"\n", "ros2.transport = \"udp\""),
            (
                "[ros2.dds]\ninterfaces = [\"eth0\"]\n",
                "ros2.dds.interfaces[0] = \"eth0\"",
            ),
            ("[ros2.dds]\nservices = \"connext\"\n", "ros2.dds.services"),
        ] {
            let err = format!("{:#}", FileConfig::parse("lab.toml", text).unwrap_err());
            assert!(
                err.contains("lab.toml") && err.contains(expected),
                "{text}: {err}"
            );
        }
    }

    #[test]
    fn the_transport_comes_from_the_flag_or_the_file() {
        let zenoh = Ros2Section::default();
        assert_eq!(
            zenoh.transport(None, None, false).unwrap(),
            Transport::Zenoh(ZenohConfig::peer_of("tcp/127.0.0.1:7447"))
        );
        assert_eq!(
            zenoh
                .transport(None, Some("tcp/127.0.0.1:9000"), true)
                .unwrap(),
            Transport::Zenoh(ZenohConfig::router("tcp/127.0.0.1:9000"))
        );
        let file = FileConfig::parse(
            "lab.toml",
            "[ros2]\ntransport = \"dds\"\n[ros2.dds]\ninterfaces = [\"127.0.0.1\"]\n\
             services = \"cyclonedds\"\n",
        )
        .unwrap();
        let dds = file.ros2.transport(None, None, false).unwrap();
        assert_eq!(
            dds,
            Transport::Dds(DdsConfig {
                interfaces: vec![IpAddr::from([127, 0, 0, 1])],
                services: ServiceMapping::CycloneDds,
            })
        );
        assert!(describe(&dds, 0).contains("127.0.0.1 (cyclonedds services)"));
        let err = file
            .ros2
            .transport(None, Some("tcp/127.0.0.1:9000"), false)
            .unwrap_err()
            .to_string();
        assert!(err.contains("--zenoh"), "{err}");
        assert!(matches!(
            file.ros2.transport(Some("zenoh"), None, false).unwrap(),
            Transport::Zenoh(_)
        ));
        let err = zenoh.transport(Some("ros1"), None, false).unwrap_err();
        assert!(err.to_string().contains("--transport = \"ros1\""), "{err}");
    }
}
