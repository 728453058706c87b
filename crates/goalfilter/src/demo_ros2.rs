//! `demo --robot ros2`: the session on a ROS 2 arm through the bridge. The scene file says what
//! the objects are; where they are, and where the end effector is, comes from `/tf`. A person
//! drives (a joystick through ROS 2, the keyboard, a gamepad, or UDP); there is no simulated
//! participant, since it lives in the simulator's world.

use std::time::Duration;

use anyhow::{Context, Result};
use goalfilter_core::{Goal, InputDevice, Participant, Unknown};
use goalfilter_ros2::bridge::Ros2Workcell;
use goalfilter_ros2::node::{Node, NodeConfig, Transport};
use goalfilter_ros2::viz::{Shown, Viz};
use goalfilter_session::{
    JudgedTask, SessionConfig, SkillJobs, ThreadedSkills, session_in, skill_work,
};
use goalfilter_sim::Scene;

use crate::demo_cmd::{DemoArgs, Outcome, TransitionSpec, check, run_watched, with_lane};
use crate::ros2_config::Ros2Section;
use crate::runtime::Pace;

/// A person at a ROS 2 arm.
type Device = Box<dyn Participant<Ros2Workcell> + Send>;

/// Who drives a ROS 2 arm, and the keyboard's raw-terminal guard (kept until the end). With a
/// task, the person's device is judged on it ([`JudgedTask`]).
fn device_for(
    args: &DemoArgs,
    (ros2, transport): (&Ros2Section, &Transport),
    task: Option<Vec<Goal>>,
) -> Result<(Device, Option<crate::keyboard::RawTerminal>)> {
    Ok(match args.user.as_str() {
        "ros2-joy" => {
            let joy =
                crate::joy_input::open(transport.clone(), ros2.domain, &ros2.topics.joy, ros2.joy)?;
            (given(joy, task), None)
        }
        "keyboard" => {
            let (keyboard, terminal) = crate::keyboard::open()?;
            (given(keyboard, task), Some(terminal))
        }
        #[cfg(feature = "gamepad")]
        "gamepad" => (given(crate::gamepad::open()?, task), None),
        user => {
            let udp = crate::udp_input::UdpInput::open(crate::demo_cmd::udp_address(user)?)?;
            (given(udp, task), None)
        }
    })
}

/// The person at `device`, given `task` (judged on what the arm perceives) or none.
fn given<D: InputDevice<Ros2Workcell> + Send + 'static>(
    device: D,
    task: Option<Vec<Goal>>,
) -> Device {
    match task {
        Some(goals) => Box::new(JudgedTask::new(device, goals)),
        None => Box::new(Unknown(device)),
    }
}

/// The task the person is given: the scenario's first `--tasks` tasks when the scene has a
/// scenario (a built-in scene, or `NAME.scenario.toml` beside the scene file), else none.
fn task_of(args: &DemoArgs, scene: &Scene) -> Result<Option<Vec<Goal>>> {
    let path = std::path::Path::new(&args.scene);
    if path.exists() && !crate::demo_cmd::scenario_beside(path)?.exists() {
        return Ok(None);
    }
    let scenario = crate::demo_cmd::scenario_for(&args.scene, scene)?;
    crate::demo_cmd::goals_of(&scenario, args.tasks).map(Some)
}

/// Publishes the belief as markers and JSON ten times a second.
fn shown_in_ros(mut viz: Viz) -> crate::runtime::Watch<Ros2Workcell> {
    let mut last: Option<Duration> = None;
    let mut plan_m = Vec::new();
    let mut failed = false;
    Box::new(move |timing, report, session| {
        if last.is_some_and(|t| timing.now.saturating_sub(t) < SHOW_EVERY) {
            return;
        }
        last = Some(timing.now);
        let map = session.controller().map().map(|(i, _)| i);
        session.map_plan_m(&mut plan_m);
        let shown = Shown {
            t_s: timing.now.as_secs_f64(),
            belief: session.controller().belief(),
            map: map.map(|i| i.0),
            plan_m: &plan_m,
            perceived: session.perceived(),
            alpha: report.alpha,
        };
        if let Err(e) = viz.publish(&shown, goalfilter_ros2::unix_ns())
            && !failed
        {
            failed = true;
            eprintln!("the markers could not be published: {e}");
        }
    })
}

/// With `--perception CAMERA_FILE`: the camera's thread, its objects out on `/tf` and
/// `/joint_states` for the bridge to read.
fn camera_node(
    args: &DemoArgs,
    scene: &Scene,
    (transport, domain): (&Transport, u32),
    topics: &goalfilter_ros2::topics::Topics,
) -> Result<Option<crate::perceive_ros2::CameraNode>> {
    let Some(path) = &args.perception else {
        return Ok(None);
    };
    let camera = goalfilter_perception::camera_file::read_camera(path)?;
    if let goalfilter_perception::camera_file::Mount::Wrist { .. } = camera.mount {
        anyhow::bail!(
            "{}: a wrist camera on a ROS 2 arm is not supported yet (the camera's thread does \
             not have the hand's pose); give a fixed camera (world_from_camera)",
            path.display()
        );
    }
    if scene.objects.iter().all(|o| o.markers.is_empty()) {
        anyhow::bail!(
            "--perception: no object of the scene {} has markers, so the camera would find \
             nothing",
            scene.name
        );
    }
    if !args.json {
        eprintln!(
            "objects from the camera: frames on {}, through the tracker, out on {} and {}",
            topics.image, topics.tf, topics.joint_states
        );
    }
    let tracker = goalfilter_perception::tracker::Tracker::new(
        scene.clone(),
        camera,
        goalfilter_perception::tracker::TrackerConfig::default(),
    );
    crate::perceive_ros2::CameraNode::start(tracker, (transport.clone(), domain), topics.clone())
        .map(Some)
}

/// How often the markers and the belief go out.
const SHOW_EVERY: Duration = Duration::from_millis(100);

/// Runs the session the arguments describe on a ROS 2 arm.
pub(crate) fn execute(args: &DemoArgs) -> Result<Outcome> {
    let file = crate::config::load_or_default(args.config.as_deref())?;
    let (condition, rate_hz, seconds) = check(args, &file)?;
    let scene = crate::scene_cmd::load_scene(&args.scene)?;
    let ros2 = file.ros2.clone();
    let transport = ros2.transport(args.transport.as_deref(), args.zenoh.as_deref(), false)?;
    let at = crate::ros2_config::describe(&transport, ros2.domain);
    // The terminal stays raw until the run is over (the guard is dropped at the end).
    let task = task_of(args, &scene)?;
    let (device, _terminal) = device_for(args, (&ros2, &transport), task.clone())?;
    let (library, library_path) =
        crate::demo_cmd::library_for(args.library.as_deref(), scene.out_of_distribution)?;
    let spec = TransitionSpec::of(args, &file)?;
    let mut cfg = SessionConfig {
        seed: args.seed,
        epoch_unix_ms: crate::library_cmd::now_unix_ms(),
        ..file.session_config()
    };
    // A pose over the network is older than the simulator's: the section's own limit.
    cfg.safety.state_stop_after = ros2.pose_stop_after;
    let bridge = ros2.bridge();
    if !args.json {
        eprintln!(
            "goalfilter on a ROS 2 arm through {}: scene {} ({} objects), condition {}, {} drives; \
             twists to {}, poses from {} ({} in {})",
            at,
            scene.name,
            scene.objects.len(),
            condition.name(),
            args.user,
            bridge.topics.twist,
            bridge
                .topics
                .ee_pose
                .as_deref()
                .unwrap_or(&bridge.topics.tf),
            bridge.topics.ee_frame,
            bridge.topics.base_frame,
        );
        match &task {
            Some(goals) => eprintln!(
                "the task: {} (judged on what the arm perceives; the run ends when it is done)",
                goals
                    .iter()
                    .map(ToString::to_string)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            None => eprintln!("no task (the scene has no scenario): the run ends on quit"),
        }
    }
    let camera = camera_node(args, &scene, (&transport, ros2.domain), &bridge.topics)?;
    let make = move || -> Result<crate::runtime::Parts<Ros2Workcell>> {
        let node = Node::open(NodeConfig {
            name: "goalfilter".into(),
            namespace: "/".into(),
            domain: ros2.domain,
            transport,
        })
        .context("opening goalfilter's ROS 2 node")?;
        let mut workcell =
            Ros2Workcell::new(scene, node, bridge).context("declaring the bridge's topics")?;
        let watch = shown_in_ros(workcell.viz().context("declaring the markers' topics")?);
        let (transitions, ahead) = spec.lanes(cfg.anticipate)?;
        let skills: Box<dyn SkillJobs> =
            Box::new(ThreadedSkills::new(move || skill_work(library))?);
        let session = with_lane(
            session_in(workcell, condition, cfg, transitions, skills)?,
            ahead,
        );
        Ok((session, device, None, Some(watch)))
    };
    let interrupt = crate::runtime::interrupt_flag()?;
    let pace = Pace::demo(rate_hz, seconds, true, &interrupt);
    let (dashboard, publisher) = crate::demo_cmd::dashboard_for(args, &pace)?;
    let (summary, real_time_priority) = run_watched(make, pace, publisher, !args.json)?;
    // The session's summary is printed whatever became of the camera.
    match camera.map(crate::perceive_ros2::CameraNode::finish) {
        Some(Ok(stats)) => eprintln!(
            "the camera: {} frames through the tracker, {} unusable",
            stats.frames, stats.broken
        ),
        Some(Err(e)) => eprintln!("the camera's thread ended early: {e:#}"),
        None => {}
    }
    crate::demo_cmd::tidy_temporary_library(&library_path, summary.skills_learnt, !args.json);
    Ok(Outcome {
        condition,
        summary,
        real_time_priority,
        baseline: None,
        dashboard,
        interrupt,
        latency: crate::summary_text::Latency::Measured,
    })
}
