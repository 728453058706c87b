//! `demo --perception CAMERA`: the session on the simulator, its objects seen through the
//! camera the file describes ([`crate::camera_world`]). The person (simulated, or at a
//! keyboard, gamepad or UDP) looks at the simulator itself; the session sees what the camera
//! saw. No recording and no comparison yet: both are built on the plain simulator.

use std::sync::{Arc, Mutex};

use anyhow::{Result, bail};
use goalfilter_perception::camera_file::read_camera;
use goalfilter_session::{
    InlineSkills, SessionConfig, SkillJobs, ThreadedSkills, session_in, skill_work,
};
use goalfilter_sim::{SimConfig, World};

use crate::camera_world::{CameraStats, CameraWorld, LooksAtTheWorld};
use crate::demo_cmd::{
    DemoArgs, Outcome, TransitionSpec, banner, check, goals_of, library_for, run_watched,
    scenario_for, with_lane,
};
use crate::runtime::Pace;

/// Runs the session the arguments describe, on the simulator seen through a camera.
pub(crate) fn execute(args: &DemoArgs) -> Result<Outcome> {
    let Some(camera_file) = &args.perception else {
        bail!("demo --perception: no camera file");
    };
    refuse(args)?;
    let file = crate::config::load_or_default(args.config.as_deref())?;
    let (condition, rate_hz, seconds) = check(args, &file)?;
    let scene = crate::scene_cmd::load_scene(&args.scene)?;
    if scene.objects.iter().all(|o| o.markers.is_empty()) {
        bail!(
            "--perception: no object of {} has markers, so the camera would find nothing",
            args.scene
        );
    }
    let camera = read_camera(camera_file)?;
    let scenario = scenario_for(&args.scene, &scene)?;
    let goals = goals_of(&scenario, args.tasks)?;
    let (device, _terminal) = crate::demo_cmd::device_for(args, &goals)?;
    let (library, library_path) = library_for(args.library.as_deref(), scene.out_of_distribution)?;
    let spec = TransitionSpec::of(args, &file)?;
    let cfg = SessionConfig {
        seed: args.seed,
        epoch_unix_ms: crate::library_cmd::now_unix_ms(),
        ..file.session_config()
    };
    let live = !args.json;
    if live {
        banner(args, &scene.name, condition, goals.len(), &library_path);
        eprintln!(
            "the objects are seen through {} ({} × {} px) at {} frames a second",
            camera_file.display(),
            camera.info.width_px,
            camera.info.height_px,
            args.camera_fps
        );
    }
    let (fast, fps, latency_s) = (args.fast, args.camera_fps, spec.latency.as_secs_f64());
    let stats = Arc::new(Mutex::new(CameraStats::default()));
    let shared = Arc::clone(&stats);
    let make = move || -> Result<crate::runtime::Parts<CameraWorld>> {
        let (transitions, ahead) = spec.lanes(cfg.anticipate)?;
        let skills: Box<dyn SkillJobs> = if fast {
            Box::new(InlineSkills::new(skill_work(library)?))
        } else {
            Box::new(ThreadedSkills::new(move || skill_work(library))?)
        };
        let world = CameraWorld::new(World::new(scene, SimConfig::default()), camera, fps, !fast)?;
        let session = with_lane(
            session_in(world, condition, cfg, transitions, skills)?,
            ahead,
        );
        let watch: crate::runtime::Watch<CameraWorld> = Box::new(move |_, _, session| {
            if let Ok(mut s) = shared.try_lock() {
                *s = session.workcell().stats();
            }
        });
        Ok((
            session,
            Box::new(LooksAtTheWorld(device)),
            None,
            Some(watch),
        ))
    };
    let interrupt = crate::runtime::interrupt_flag()?;
    let pace = Pace::demo(rate_hz, seconds, !fast, &interrupt);
    let (dashboard, publisher) = crate::demo_cmd::dashboard_for(args, &pace)?;
    let (summary, real_time_priority) = run_watched(make, pace, publisher, live)?;
    crate::demo_cmd::tidy_temporary_library(&library_path, summary.skills_learnt, live);
    if live {
        say(stats.lock().map(|s| *s).unwrap_or_default());
    }
    Ok(Outcome {
        condition,
        summary,
        real_time_priority,
        baseline: None,
        dashboard,
        interrupt,
        latency: if fast {
            crate::summary_text::Latency::Simulated(latency_s)
        } else {
            crate::summary_text::Latency::Measured
        },
    })
}

/// What `--perception` does not do yet, or takes no part of.
fn refuse(args: &DemoArgs) -> Result<()> {
    if args.record.is_some() {
        bail!("--perception: recording a session seen through a camera is not supported yet");
    }
    if !(args.camera_fps.is_finite() && (1.0..=120.0).contains(&args.camera_fps)) {
        bail!("--camera-fps {}: expected 1 to 120", args.camera_fps);
    }
    Ok(())
}

/// The line on how the camera did.
fn say(s: CameraStats) {
    #[allow(clippy::cast_precision_loss)]
    let per_frame = s.objects_seen as f64 / s.frames.max(1) as f64;
    eprintln!(
        "camera: {} frames processed, {per_frame:.1} objects seen a frame, {} dropped (the last \
         still in work), {} failed",
        s.frames, s.dropped, s.failed
    );
}
