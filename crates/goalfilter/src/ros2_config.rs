//! The configuration file's `[ros2]` section: where the ROS 2 side is (the Zenoh endpoint, the
//! domain, topic and frame names, the gripper's widths), how stale a pose may be, and which
//! `Joy` axis and button is which. `demo --robot ros2` and `sim-node` both read it, so a robot
//! and goalfilter given the same file agree on every name.

use std::time::Duration;

use anyhow::{Result, bail};
use goalfilter_ros2::bridge::BridgeConfig;
use goalfilter_ros2::topics::Topics;
use serde::{Deserialize, Serialize};

use crate::joy_input::JoyMapping;

/// The `[ros2]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub(crate) struct Ros2Section {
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
}

impl Default for Ros2Section {
    fn default() -> Self {
        let bridge = BridgeConfig::default();
        Self {
            zenoh: crate::sim_node_cmd::ROUTER_ENDPOINT.into(),
            domain: 0,
            pose_stop_after: Duration::from_millis(100),
            link_timeout: bridge.link_timeout,
            gripper_timeout: bridge.gripper_timeout,
            gripper_result_timeout: bridge.gripper_result_timeout,
            grasp_tolerance_m: bridge.grasp_tolerance_m,
            topics: bridge.topics,
            joy: JoyMapping::default(),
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
        check_endpoint("ros2.zenoh", &self.zenoh)?;
        if self.domain > MAX_DOMAIN {
            bail!(
                "ros2.domain = {}: expected a ROS domain id, 0 to {MAX_DOMAIN}",
                self.domain
            );
        }
        for (key, d) in [
            ("pose_stop_after_s", self.pose_stop_after),
            ("link_timeout_s", self.link_timeout),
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
            gripper_timeout: self.gripper_timeout,
            gripper_result_timeout: self.gripper_result_timeout,
            grasp_tolerance_m: self.grasp_tolerance_m,
        }
    }

    /// The endpoint: `flag` if given, else the file's.
    pub(crate) fn endpoint<'a>(&'a self, flag: Option<&'a str>) -> &'a str {
        flag.unwrap_or(&self.zenoh)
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
        ] {
            let err = format!("{:#}", FileConfig::parse("lab.toml", text).unwrap_err());
            assert!(
                err.contains("lab.toml") && err.contains(expected),
                "{text}: {err}"
            );
        }
    }
}
