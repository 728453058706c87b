//! `sim-node --camera`: a simulated camera on the wire. At its rate the simulator's objects are
//! drawn as the camera would see their markers (as `demo --perception` draws them: noise,
//! blur, a lighting gradient) and go out as `sensor_msgs/msg/Image` (`mono8`) on the config's
//! `ros2.topics.image`, stamped when the scene was as drawn. Drawing runs on a thread of its
//! own, so the simulator keeps its rate: a frame that comes due while the last is still being
//! drawn is dropped, as a busy camera drops frames.

use std::sync::mpsc::{SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;
use std::time::Duration;

use anyhow::{Context, Result};
use goalfilter_core::{ObjectState, PerceivedState, Pose, SceneSource};
use goalfilter_perception::camera_file::Camera;
use goalfilter_perception::synth::{Renderer, scene_tags};
use goalfilter_ros2::msgs::{Header, Image, Time};
use goalfilter_ros2::node::{Node, NodeConfig, Transport};
use goalfilter_sim::{Scene, World};

/// The scene as the camera is to draw it.
struct Shot {
    objects: Vec<ObjectState>,
    world_from_ee: Pose,
    stamp_unix_ns: i64,
}

/// The camera: its thread, and when its next frame is due.
pub(crate) struct SimCamera {
    to: Option<SyncSender<Shot>>,
    thread: Option<JoinHandle<Result<u64>>>,
    period: Duration,
    next: Duration,
    /// Frames that came due while the last was still being drawn.
    pub dropped: u64,
}

impl SimCamera {
    /// Starts the camera's thread, publishing on `topic` through `transport`.
    ///
    /// # Errors
    /// When its thread cannot be started (its node opens on the thread; a failure there ends
    /// the thread, and [`SimCamera::finish`] reports it).
    pub(crate) fn start(
        scene: Scene,
        camera: Camera,
        fps: f64,
        (transport, domain): (Transport, u32),
        topic: String,
    ) -> Result<Self> {
        let (to, shots) = sync_channel::<Shot>(1);
        let thread = std::thread::Builder::new()
            .name("goalfilter-sim-camera".into())
            .spawn(move || -> Result<u64> {
                let mut node = Node::open(NodeConfig {
                    name: "goalfilter_sim_camera".into(),
                    namespace: "/".into(),
                    domain,
                    transport,
                })
                .context("opening the simulated camera's ROS 2 node")?;
                let mut images = node
                    .publisher::<Image>(&topic, 2)
                    .with_context(|| format!("publishing on {topic}"))?;
                let effects = crate::camera_world::effects();
                let mut renderer = Renderer::new(&camera.info);
                renderer.keep_background(effects.seed);
                let mut frames = 0;
                while let Ok(shot) = shots.recv() {
                    let world_from_camera = camera.mount.world_from_camera(&shot.world_from_ee);
                    let tags = scene_tags(&scene, &shot.objects, &world_from_camera);
                    let picture = renderer.render(&tags, &effects);
                    let image = Image {
                        header: Header {
                            stamp: Time::from_unix_ns(shot.stamp_unix_ns),
                            frame_id: format!("{}_optical_frame", camera.name),
                        },
                        height: picture.height_px,
                        width: picture.width_px,
                        encoding: "mono8".into(),
                        is_bigendian: 0,
                        step: picture.width_px,
                        data: picture.pixels,
                    };
                    images.publish(&image, goalfilter_ros2::unix_ns())?;
                    frames += 1;
                }
                Ok(frames)
            })
            .context("starting the simulated camera's thread")?;
        Ok(Self {
            to: Some(to),
            thread: Some(thread),
            period: Duration::from_secs_f64(1.0 / fps),
            next: Duration::ZERO,
            dropped: 0,
        })
    }

    /// After a step of `world`: hands the scene to the camera when a frame is due.
    pub(crate) fn step(&mut self, world: &World) {
        let now = world.time();
        if now < self.next {
            return;
        }
        while self.next <= now {
            self.next += self.period;
        }
        let mut seen = PerceivedState::default();
        world.perceive(now, &mut seen);
        let shot = Shot {
            objects: seen.objects,
            world_from_ee: seen.robot.world_from_ee,
            stamp_unix_ns: goalfilter_ros2::unix_ns(),
        };
        if let Some(to) = &self.to
            && let Err(TrySendError::Full(_)) = to.try_send(shot)
        {
            self.dropped += 1;
        }
    }

    /// Stops the camera after the frame it is on: the frames it published.
    ///
    /// # Errors
    /// What ended its thread early (its node, or a frame it could not send).
    pub(crate) fn finish(mut self) -> Result<u64> {
        self.to.take();
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(frames)) => frames,
            Some(Err(_)) => anyhow::bail!("the simulated camera's thread panicked"),
            None => Ok(0),
        }
    }
}
