//! `demo --perception CAMERA`: the simulator, with its objects seen through a camera instead of
//! read from its state. At the camera's rate, the simulator's objects are drawn as the camera
//! would see their markers (`synth::scene_tags`, with noise and blur), the picture goes through
//! the detector and the tracker, and the session perceives the objects where the tracker puts
//! them, with when each was seen; an object whose tag is hidden or facing away keeps its last
//! pose. The arm's own state and what the gripper holds are still the simulator's, as a real
//! arm measures its joints and its gripper. An object in the gripper moves with the hand (as
//! MoveIt's attached objects do): its pose in the hand is fixed when it is grasped, from where
//! the camera last saw it, and where the hand leaves it stands until the camera sees it again.
//!
//! In real time the camera works on its own thread, so the control loop never waits for a
//! picture: a frame is taken only when the last one is done (else it is dropped, as a busy
//! camera driver drops frames), and its objects reach the session when it is processed. In
//! virtual time (`--fast`) each frame is processed at once, so a run is repeatable.

use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::thread::JoinHandle;
use std::time::Duration;

use anyhow::{Context, Result};
use goalfilter_core::judge::JudgeConfig;
use goalfilter_core::{
    DeviceView, GroundTruth, HumanInput, InputDevice, ObjectState, Participant, PerceivedState,
    Pose, Robot, RobotCommand, RobotState, SceneSource,
};
use goalfilter_perception::camera_file::Camera;
use goalfilter_perception::detect::Detector;
use goalfilter_perception::synth::{Effects, Renderer, scene_tags};
use goalfilter_perception::tracker::{Tracker, TrackerConfig};
use goalfilter_session::Workcell;
use goalfilter_sim::{Held, Scene, World};

/// The simulated camera's picture quality: a little sensor noise and lens blur, as in the
/// example pictures.
pub(crate) fn effects() -> Effects {
    Effects {
        noise_sigma: 2.0,
        blur_radius_px: 1,
        gradient: 0.15,
        occluders: Vec::new(),
        seed: 1,
    }
}

/// A frame to process: the simulator's objects and the hand when it was taken.
struct Shot {
    objects: Vec<ObjectState>,
    world_from_ee: Pose,
    at: Duration,
}

/// What a processed frame gave: every object as the tracker now has it.
struct Seen {
    objects: Vec<ObjectState>,
    /// Objects seen in this frame.
    seen: usize,
}

/// Drawing, detection and tracking, wherever they run.
struct CameraWork {
    renderer: Renderer,
    detector: Detector,
    tracker: Tracker,
    effects: Effects,
}

impl CameraWork {
    fn new(scene: Scene, camera: Camera) -> Self {
        let effects = effects();
        let mut renderer = Renderer::new(&camera.info);
        renderer.keep_background(effects.seed);
        Self {
            renderer,
            detector: Detector::new(),
            tracker: Tracker::new(scene, camera, TrackerConfig::default()),
            effects,
        }
    }

    fn process(&mut self, shot: Shot) -> Result<Seen> {
        let world_from_camera = self
            .tracker
            .camera()
            .mount
            .world_from_camera(&shot.world_from_ee);
        let tags = scene_tags(self.tracker.scene(), &shot.objects, &world_from_camera);
        let picture = self.renderer.render(&tags, &self.effects);
        let sightings = self.detector.detect(&picture)?;
        let report = self
            .tracker
            .update(&sightings, shot.at, &shot.world_from_ee);
        let mut out = PerceivedState {
            objects: shot.objects,
            ..PerceivedState::default()
        };
        self.tracker.perceive_into(&mut out);
        Ok(Seen {
            objects: out.objects,
            seen: report.seen.len(),
        })
    }
}

/// Where the camera's work runs.
enum Run {
    /// On the control thread, at once (virtual time).
    Inline(Box<CameraWork>),
    /// On its own thread; `waiting` while a frame is out.
    Worker {
        to: Option<SyncSender<Shot>>,
        from: Receiver<Result<Seen>>,
        thread: Option<JoinHandle<()>>,
        waiting: bool,
    },
}

/// How the camera did over a run.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct CameraStats {
    /// Frames processed.
    pub frames: u64,
    /// Frames not taken because the last was still being processed.
    pub dropped: u64,
    /// Objects seen, summed over frames.
    pub objects_seen: u64,
    /// Frames the detector failed on.
    pub failed: u64,
}

/// The simulator with its objects seen through a camera.
pub(crate) struct CameraWorld {
    world: World,
    now: Duration,
    period: Duration,
    next_frame: Duration,
    run: Run,
    /// The objects as the camera last had them, or as the hand carried them.
    objects: Vec<ObjectState>,
    /// The object in the gripper (its index) and its pose in the hand, fixed at the grasp.
    carried: Option<(usize, Pose)>,
    /// Where the hand carried each object, and since when: it stands until a later sighting.
    by_hand: Vec<Option<(Pose, Duration)>>,
    stats: CameraStats,
}

impl std::fmt::Debug for CameraWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CameraWorld")
            .field("now", &self.now)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

impl CameraWorld {
    /// `world` seen through `camera` at `fps`; `threaded` puts the camera's work on its own
    /// thread (real time).
    pub(crate) fn new(world: World, camera: Camera, fps: f64, threaded: bool) -> Result<Self> {
        let mut work = CameraWork::new(world.scene().clone(), camera);
        let mut first = PerceivedState::default();
        work.tracker.perceive_into(&mut first);
        let run = if threaded {
            let (to, requests) = sync_channel::<Shot>(1);
            let (results, from) = sync_channel::<Result<Seen>>(1);
            let thread = std::thread::Builder::new()
                .name("goalfilter-camera".into())
                .spawn(move || {
                    while let Ok(shot) = requests.recv() {
                        if results.send(work.process(shot)).is_err() {
                            break;
                        }
                    }
                })
                .context("starting the camera's thread")?;
            Run::Worker {
                to: Some(to),
                from,
                thread: Some(thread),
                waiting: false,
            }
        } else {
            Run::Inline(Box::new(work))
        };
        let by_hand = vec![None; first.objects.len()];
        Ok(Self {
            world,
            now: Duration::ZERO,
            period: Duration::from_secs_f64(1.0 / fps),
            next_frame: Duration::ZERO,
            run,
            objects: first.objects,
            carried: None,
            by_hand,
            stats: CameraStats::default(),
        })
    }

    /// How the camera did so far.
    pub(crate) fn stats(&self) -> CameraStats {
        self.stats
    }

    /// The simulator itself (what the simulated person looks at).
    pub(crate) fn world(&self) -> &World {
        &self.world
    }

    fn take(&mut self, seen: Result<Seen>) {
        match seen {
            Ok(seen) => {
                self.objects = seen.objects;
                self.stats.frames += 1;
                self.stats.objects_seen += seen.seen as u64;
                // Where the hand put an object stands until the camera sees it since.
                for (o, by_hand) in self.objects.iter_mut().zip(&mut self.by_hand) {
                    match *by_hand {
                        Some((_, since)) if o.seen_at > since => *by_hand = None,
                        Some((pose, _)) => o.world_from_object = pose,
                        None => {}
                    }
                }
            }
            Err(_) => self.stats.failed += 1,
        }
    }

    /// Moves the object in the gripper with the hand.
    fn carry(&mut self) {
        let hand = self.world.world_from_ee();
        let held = match self.world.held() {
            Held::Object { index, .. } => Some(index),
            _ => None,
        };
        self.carried = match (held, self.carried) {
            (Some(index), Some((i, in_hand))) if i == index => Some((i, in_hand)),
            (Some(index), _) => self
                .objects
                .get(index)
                .map(|o| (index, hand.inverse().compose(&o.world_from_object))),
            (None, _) => None,
        };
        if let Some((i, in_hand)) = self.carried
            && let (Some(o), Some(by_hand)) = (self.objects.get_mut(i), self.by_hand.get_mut(i))
        {
            o.world_from_object = hand.compose(&in_hand);
            *by_hand = Some((o.world_from_object, self.now));
        }
    }

    /// Takes a frame if one is due, and collects a processed one.
    fn camera_step(&mut self) {
        if let Run::Worker { from, waiting, .. } = &mut self.run
            && *waiting
            && let Ok(seen) = from.try_recv()
        {
            *waiting = false;
            self.take(seen);
        }
        if self.now < self.next_frame {
            return;
        }
        while self.next_frame <= self.now {
            self.next_frame += self.period;
        }
        if let Run::Worker { waiting: true, .. } = self.run {
            // The camera is still on the last frame: this one is lost.
            self.stats.dropped += 1;
            return;
        }
        let mut truth = PerceivedState::default();
        self.world.perceive(self.now, &mut truth);
        let shot = Shot {
            objects: truth.objects,
            world_from_ee: truth.robot.world_from_ee,
            at: self.now,
        };
        match &mut self.run {
            Run::Inline(work) => {
                let seen = work.process(shot);
                self.take(seen);
            }
            Run::Worker { to, waiting, .. } => match to.as_ref().map(|to| to.try_send(shot)) {
                Some(Ok(())) => *waiting = true,
                Some(Err(TrySendError::Full(_))) => self.stats.dropped += 1,
                Some(Err(TrySendError::Disconnected(_))) | None => self.stats.failed += 1,
            },
        }
    }
}

impl Drop for CameraWorld {
    fn drop(&mut self) {
        if let Run::Worker { to, thread, .. } = &mut self.run {
            // No more frames: the thread ends after the one it is on.
            to.take();
            if let Some(thread) = thread.take() {
                let _ = thread.join();
            }
        }
    }
}

impl Robot for CameraWorld {
    fn state(&self) -> RobotState {
        self.world.state()
    }

    fn command(&mut self, command: &RobotCommand, dt: Duration) -> goalfilter_core::Result<()> {
        self.world.command(command, dt)?;
        self.now += dt;
        self.camera_step();
        self.carry();
        Ok(())
    }
}

impl SceneSource for CameraWorld {
    /// The arm and what it holds from the simulator; the objects from the camera.
    fn perceive(&self, now: Duration, out: &mut PerceivedState) {
        self.world.perceive(now, out);
        out.objects.clone_from(&self.objects);
    }
}

impl Workcell for CameraWorld {
    fn scene(&self) -> &Scene {
        self.world.scene()
    }

    fn judge_config(&self) -> JudgeConfig {
        Workcell::judge_config(&self.world)
    }
}

/// A person who looks at the simulator itself (the real scene), not at what the camera saw.
pub(crate) struct LooksAtTheWorld(pub Box<dyn Participant<World> + Send>);

impl InputDevice<CameraWorld> for LooksAtTheWorld {
    fn name(&self) -> &'static str {
        self.0.name()
    }

    fn poll(&mut self, view: &DeviceView<'_, CameraWorld>) -> Option<HumanInput> {
        let inner = DeviceView {
            now: view.now,
            world: view.world.world(),
            arm_twist: view.arm_twist,
            offer: view.offer,
        };
        self.0.poll(&inner)
    }

    fn finished(&self) -> bool {
        self.0.finished()
    }
}

impl GroundTruth for LooksAtTheWorld {
    fn succeeded(&self) -> Option<bool> {
        self.0.succeeded()
    }

    fn goals_done(&self) -> Option<usize> {
        self.0.goals_done()
    }

    fn true_goal(&self) -> Option<&goalfilter_core::Goal> {
        self.0.true_goal()
    }

    fn control_phase(&self) -> Option<goalfilter_core::ControlPhase> {
        self.0.control_phase()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use goalfilter_perception::camera_file::read_camera;
    use goalfilter_sim::{SimConfig, builtin_scene};

    fn kitchen_through_the_example_camera(threaded: bool) -> CameraWorld {
        let camera = read_camera(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../examples/perception/camera.yaml"),
        )
        .unwrap();
        let world = World::new(builtin_scene("kitchen").unwrap(), SimConfig::default());
        CameraWorld::new(world, camera, 15.0, threaded).unwrap()
    }

    #[test]
    fn in_virtual_time_every_frame_is_seen_at_once_and_objects_are_where_they_are() {
        let mut cw = kitchen_through_the_example_camera(false);
        let still = RobotCommand::default();
        for _ in 0..100 {
            cw.command(&still, Duration::from_millis(10)).unwrap();
        }
        let stats = cw.stats();
        assert_eq!(
            (stats.frames, stats.dropped, stats.failed),
            (15, 0, 0),
            "{stats:?}"
        );
        // Eight of the kitchen's objects carry markers, all in view.
        assert_eq!(stats.objects_seen, 15 * 8, "{stats:?}");
        let (mut seen, mut truth) = (PerceivedState::default(), PerceivedState::default());
        cw.perceive(Duration::from_secs(1), &mut seen);
        cw.world().perceive(Duration::from_secs(1), &mut truth);
        for (s, t) in seen.objects.iter().zip(&truth.objects) {
            assert_eq!(s.id, t.id);
            if s.id.as_str() == "table" {
                // No marker: where the scene file has it, never seen.
                assert_eq!(s.seen_at, Duration::ZERO);
                continue;
            }
            let off_m = (s.world_from_object.position_m - t.world_from_object.position_m).norm();
            assert!(off_m < 0.01, "{}: {off_m:.4} m off", s.id);
            assert!(
                s.seen_at > Duration::from_millis(900),
                "{}: seen at {:?}",
                s.id,
                s.seen_at
            );
        }
        assert_eq!(seen.robot, truth.robot, "the arm is the simulator's own");
    }

    #[test]
    fn an_object_in_the_gripper_moves_with_the_hand_between_frames() {
        let camera = read_camera(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../examples/perception/camera.yaml"),
        )
        .unwrap();
        let mut world = World::new(builtin_scene("kitchen").unwrap(), SimConfig::default());
        world.teleport_ee(Pose::from_position_m(0.50, -0.20, 0.05));
        // One frame a second: the camera sees the mug at the start and not again for a while.
        let mut cw = CameraWorld::new(world, camera, 1.0, false).unwrap();
        let close = RobotCommand {
            gripper: goalfilter_core::Gripper::Closed,
            ..RobotCommand::default()
        };
        for _ in 0..10 {
            cw.command(&close, Duration::from_millis(10)).unwrap();
        }
        assert!(
            matches!(cw.world().held(), Held::Object { .. }),
            "the mug is held"
        );
        let lift = RobotCommand {
            twist: goalfilter_core::Twist::linear(0.0, 0.2, 0.1),
            ..close
        };
        for _ in 0..50 {
            cw.command(&lift, Duration::from_millis(10)).unwrap();
        }
        assert_eq!(cw.stats().frames, 1, "no second frame yet");
        let (mut seen, mut truth) = (PerceivedState::default(), PerceivedState::default());
        cw.perceive(Duration::ZERO, &mut seen);
        cw.world().perceive(Duration::ZERO, &mut truth);
        let mug = |p: &PerceivedState| {
            p.objects
                .iter()
                .find(|o| o.id.as_str() == "mug")
                .unwrap()
                .world_from_object
                .position_m
        };
        let off_m = (mug(&seen) - mug(&truth)).norm();
        assert!(
            off_m < 0.01,
            "the carried mug is {off_m:.4} m from where it is"
        );
        // Let go: it stays where the hand left it until the camera sees it again.
        let left = mug(&seen);
        for _ in 0..10 {
            cw.command(&RobotCommand::default(), Duration::from_millis(10))
                .unwrap();
        }
        assert_eq!(cw.stats().frames, 1, "still no second frame");
        cw.perceive(Duration::ZERO, &mut seen);
        assert_eq!(mug(&seen), left);
    }

    #[test]
    fn in_real_time_the_camera_works_beside_the_control_loop() {
        let mut cw = kitchen_through_the_example_camera(true);
        let still = RobotCommand::default();
        let start = std::time::Instant::now();
        // Bounded: a few seconds at most, on a loaded machine.
        while cw.stats().frames < 3 && start.elapsed() < Duration::from_secs(20) {
            cw.command(&still, Duration::from_millis(10)).unwrap();
            std::thread::sleep(Duration::from_millis(10));
        }
        let stats = cw.stats();
        assert!(stats.frames >= 3 && stats.failed == 0, "{stats:?}");
        let mut seen = PerceivedState::default();
        cw.perceive(Duration::ZERO, &mut seen);
        let mug = seen
            .objects
            .iter()
            .find(|o| o.id.as_str() == "mug")
            .unwrap();
        assert!(mug.seen_at > Duration::ZERO, "the mug was seen");
        // Dropping it stops the camera's thread (the test would hang otherwise).
        drop(cw);
    }
}
