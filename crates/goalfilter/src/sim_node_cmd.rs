//! `goalfilter sim-node`: the kinematic simulator as a ROS 2 robot, over `rmw_zenoh`'s wire or
//! DDS's, at a fixed rate until Ctrl-C (or `--seconds`). With `--zenoh-router` it is the Zenoh
//! router itself (as `rmw_zenohd` is), so nothing else needs to run; DDS needs no router.
//! With `--camera` the objects are not published: a simulated camera publishes pictures of
//! their markers instead ([`crate::sim_camera`]), for a marker detector to find them.

use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::Args;
use goalfilter_ros2::node::{Node, NodeConfig};
use goalfilter_ros2::sim_node::{SimNode, SimNodeConfig};
use goalfilter_sim::{SimConfig, World};

use crate::scene_cmd::load_scene;

/// Where `rmw_zenohd` listens.
pub(crate) const ROUTER_ENDPOINT: &str = "tcp/127.0.0.1:7447";

#[derive(Debug, Args)]
pub(crate) struct SimNodeArgs {
    /// A built-in scene's name or a scene file.
    #[arg(long, default_value = "kitchen")]
    scene: String,
    /// Be the Zenoh router, listening on --zenoh (default tcp/127.0.0.1:7447).
    #[arg(long)]
    zenoh_router: bool,
    /// The Zenoh endpoint, tcp/HOST:PORT: the router to connect to, or with --zenoh-router the
    /// one to listen on. Default: the config's ros2.zenoh (tcp/127.0.0.1:7447).
    #[arg(long)]
    zenoh: Option<String>,
    /// The wire: zenoh (ROS 2's Zenoh middleware) or dds (its default DDS ones; the config's
    /// ros2.dds section says on which interfaces). Default: the config's ros2.transport (zenoh).
    #[arg(long)]
    transport: Option<String>,
    /// The ROS domain id. Default: the config's ros2.domain (0).
    #[arg(long)]
    domain: Option<u32>,
    /// A configuration file: its ros2 section names the topics and frames (the ones
    /// `demo --robot ros2` uses with the same file).
    #[arg(long)]
    config: Option<std::path::PathBuf>,
    /// Stop after this many seconds (default: run until Ctrl-C).
    #[arg(long)]
    seconds: Option<f64>,
    /// Publish camera pictures of the objects' markers instead of the objects themselves: this
    /// camera file (a ROS camera calibration with the camera's pose added), on the config's
    /// ros2 image topic.
    #[arg(long, value_name = "CAMERA_FILE")]
    camera: Option<std::path::PathBuf>,
    /// With --camera: frames a second.
    #[arg(long, default_value_t = 15.0)]
    camera_fps: f64,
}

pub(crate) fn run(args: &SimNodeArgs) -> Result<()> {
    let scene = load_scene(&args.scene)?;
    let ros2 = crate::config::load_or_default(args.config.as_deref())?.ros2;
    let transport = ros2.transport(
        args.transport.as_deref(),
        args.zenoh.as_deref(),
        args.zenoh_router,
    )?;
    let domain = args.domain.unwrap_or(ros2.domain);
    let at = crate::ros2_config::describe(&transport, domain);
    let camera = camera_of(args, &scene)?;
    // The camera's own node: a peer of the router this one may be.
    let camera_transport =
        ros2.transport(args.transport.as_deref(), args.zenoh.as_deref(), false)?;
    let node = Node::open(NodeConfig {
        name: "goalfilter_sim".into(),
        namespace: "/".into(),
        domain,
        transport,
    })
    .with_context(|| format!("opening the ROS 2 node on {at}"))?;
    let world = World::new(scene.clone(), SimConfig::default());
    let period = world.config().step;
    let cfg = SimNodeConfig {
        topics: ros2.topics.clone(),
        publish_objects: camera.is_none(),
        ..SimNodeConfig::default()
    };
    let t = &cfg.topics;
    println!("{}", banner(args, &scene, period, &at, t, camera.is_some()));
    let mut camera = match camera {
        Some(camera) => {
            println!(
                "  objects not published: a camera ({} × {}, {} fps) publishes them on {}",
                camera.info.width_px, camera.info.height_px, args.camera_fps, t.image
            );
            Some(crate::sim_camera::SimCamera::start(
                scene.clone(),
                camera,
                args.camera_fps,
                (camera_transport, domain),
                t.image.clone(),
            )?)
        }
        None => None,
    };
    let mut robot = SimNode::new(world, node, cfg).context("declaring the simulator's topics")?;
    let stop = crate::runtime::interrupt_flag()?;
    let limit = args.seconds.map(Duration::from_secs_f64);
    let start = Instant::now();
    let mut steps = 0u32;
    while !stop.load(std::sync::atomic::Ordering::Relaxed)
        && limit.is_none_or(|l| start.elapsed() < l)
    {
        robot
            .step(goalfilter_ros2::unix_ns())
            .context("stepping the simulator")?;
        if let Some(camera) = &mut camera {
            camera.step(robot.world());
        }
        steps += 1;
        if let Some(left) = (period * steps).checked_sub(start.elapsed()) {
            std::thread::sleep(left);
        }
    }
    if let Some(camera) = camera {
        let dropped = camera.dropped;
        let frames = camera.finish()?;
        println!("sim-node: the camera published {frames} frames ({dropped} dropped while busy)");
    }
    let s = robot.stats;
    if s.steps == 0 {
        bail!("sim-node stopped before its first step");
    }
    println!(
        "sim-node: {} steps, {} twists ({} refused), {} gripper goals, {} steps stopped on a stale twist",
        s.steps, s.twists, s.bad_twists, s.gripper_goals, s.stale_steps
    );
    Ok(())
}

/// The camera file of `--camera`, checked against the scene.
fn camera_of(
    args: &SimNodeArgs,
    scene: &goalfilter_sim::Scene,
) -> Result<Option<goalfilter_perception::camera_file::Camera>> {
    let Some(path) = &args.camera else {
        return Ok(None);
    };
    if !(args.camera_fps.is_finite() && args.camera_fps > 0.0) {
        bail!(
            "--camera-fps {}: expected a positive number",
            args.camera_fps
        );
    }
    if scene.objects.iter().all(|o| o.markers.is_empty()) {
        bail!(
            "--camera: no object of the scene {} has markers, so a camera would see nothing",
            scene.name
        );
    }
    Ok(Some(goalfilter_perception::camera_file::read_camera(path)?))
}

/// What the node says it does, as it starts.
fn banner(
    args: &SimNodeArgs,
    scene: &goalfilter_sim::Scene,
    period: Duration,
    at: &str,
    t: &goalfilter_ros2::topics::Topics,
    with_camera: bool,
) -> String {
    format!(
        "sim-node: scene {} ({} objects) at {:.0} Hz, {} {}\n  twists in on {}, gripper goals on {}, {} out ({}{} in {}){}",
        scene.name,
        scene.objects.len(),
        1.0 / period.as_secs_f64(),
        if args.zenoh_router {
            "routing on"
        } else {
            "on"
        },
        at,
        t.twist,
        t.gripper_action,
        t.tf,
        t.ee_frame,
        if with_camera { "" } else { " and every object" },
        t.base_frame,
        if with_camera {
            String::new()
        } else {
            format!(", joints on {}", t.joint_states)
        },
    )
}
