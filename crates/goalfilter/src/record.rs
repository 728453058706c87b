//! Session logs (`demo --record FILE`): JSON Lines with everything a replay needs — a header
//! (the scene file's text, the whole configuration, condition, seed, rate), then per step the
//! human's input and the command sent, and every transition and skill answer at the step the
//! session took it. The log is written by a logger thread of its own; the control thread hands
//! it entries over a bounded channel and counts what it had no room for (a replay refuses a log
//! with gaps). Recording allocates on the control thread (goal names as text): it is a tool for
//! studies, not for the tightest loops.

use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};
use std::thread::JoinHandle;
use std::time::Duration;

use anyhow::{Context, Result, anyhow};
use goalfilter_core::{
    DeviceView, Goal, Gripper, GroundTruth, HumanInput, InputDevice, Participant, Plan, Twist,
    Waypoint,
};
use goalfilter_llm::{Refused, TransitionAnswer, TransitionJobs, TransitionRequest};
use goalfilter_session::{LearnRequest, PlanRequest, SkillAnswer, SkillJobs, SkillRefused};
use goalfilter_sim::World;
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::runtime::Device;

/// The log's format name, in its header.
pub(crate) const LOG_FORMAT: &str = "goalfilter-session-log";
/// The version of that format.
pub(crate) const LOG_VERSION: u32 = 1;

/// The first line of a log.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct Header {
    pub format: String,
    pub version: u32,
    /// The scene's name.
    pub scene: String,
    /// The scene file's text, so a replay does not depend on the file or the built-in staying
    /// the same.
    pub scene_toml: String,
    /// The whole configuration, as `goalfilter config default` writes it.
    pub config_toml: String,
    pub condition: String,
    pub user: String,
    pub seed: u64,
    pub rate_hz: f64,
    pub seconds: f64,
    pub epoch_unix_ms: i64,
}

/// A twist as two triples.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct TwistRecord {
    pub linear_m_per_s: [f64; 3],
    pub angular_rad_per_s: [f64; 3],
}

impl From<Twist> for TwistRecord {
    fn from(t: Twist) -> Self {
        Self {
            linear_m_per_s: t.linear_m_per_s.into(),
            angular_rad_per_s: t.angular_rad_per_s.into(),
        }
    }
}

impl From<TwistRecord> for Twist {
    fn from(t: TwistRecord) -> Self {
        Self {
            linear_m_per_s: t.linear_m_per_s.into(),
            angular_rad_per_s: t.angular_rad_per_s.into(),
        }
    }
}

/// A waypoint: frame `None` is the world, else an object's id.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct WaypointRecord {
    pub frame: Option<String>,
    pub position_m: [f64; 3],
    /// Quaternion coordinates `[i, j, k, w]`, exactly as held.
    pub orientation: Option<[f64; 4]>,
    pub gripper: Option<Gripper>,
    pub tolerance_m: f64,
    pub tolerance_rad: f64,
    /// Half-extents of the box any point of which will do; absent in logs before it (a point).
    #[serde(default)]
    pub extent_m: [f64; 3],
}

impl From<&Waypoint> for WaypointRecord {
    fn from(w: &Waypoint) -> Self {
        Self {
            frame: match &w.frame {
                goalfilter_core::plan::Frame::World => None,
                goalfilter_core::plan::Frame::Object(id) => Some(id.to_string()),
            },
            position_m: w.position_m.into(),
            orientation: w.orientation.map(|q| q.coords.into()),
            gripper: w.gripper,
            tolerance_m: w.tolerance_m,
            tolerance_rad: w.tolerance_rad,
            extent_m: w.extent_m.into(),
        }
    }
}

impl From<&WaypointRecord> for Waypoint {
    fn from(w: &WaypointRecord) -> Self {
        Self {
            frame: w
                .frame
                .as_ref()
                .map_or(goalfilter_core::plan::Frame::World, |id| {
                    goalfilter_core::plan::Frame::Object(goalfilter_core::ObjectId::new(id))
                }),
            position_m: Vector3::from(w.position_m),
            orientation: w
                .orientation
                .map(|c| UnitQuaternion::new_unchecked(Quaternion::from(c))),
            gripper: w.gripper,
            tolerance_m: w.tolerance_m,
            tolerance_rad: w.tolerance_rad,
            extent_m: Vector3::from(w.extent_m),
        }
    }
}

/// One line of a log after the header.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub(crate) enum Entry {
    Header(Header),
    /// What the device gave at a step (`None`: nothing new), and the goal it was working on.
    Input {
        t_ns: u64,
        twist: Option<TwistRecord>,
        input_t_ns: Option<u64>,
        gripper: Option<Gripper>,
        true_goal: Option<String>,
    },
    /// A transition answer, as the session took it.
    Transition {
        t_ns: u64,
        id: u64,
        prior: Vec<(String, f64)>,
        coverage: f64,
        counted: usize,
        latency_ns: u64,
        /// The backend's failure, as displayed (absent in records before it was kept).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        error: Option<String>,
    },
    /// Plans, as the session took them.
    Plans {
        t_ns: u64,
        plans: Vec<(String, Option<Vec<WaypointRecord>>)>,
        failures: u64,
        /// The first failure's message (absent in records before it was kept).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        first_failure: Option<String>,
    },
    /// A lesson's outcome: the new version, nothing to learn, or why not.
    Learnt {
        t_ns: u64,
        goal: String,
        version: Option<u32>,
        error: Option<String>,
    },
    /// The library failed.
    LibraryFailed {
        t_ns: u64,
        error: String,
    },
    /// The command sent to the robot at a step.
    Command {
        t_ns: u64,
        twist: TwistRecord,
        gripper: Gripper,
    },
    /// The end: what the device said, and entries the channel had no room for.
    End {
        success: Option<bool>,
        goals_done: Option<usize>,
        dropped: u64,
    },
}

pub(crate) fn ns(t: Duration) -> u64 {
    u64::try_from(t.as_nanos()).unwrap_or(u64::MAX)
}

/// The control thread's end of the log (cheap to clone).
#[derive(Debug, Clone)]
pub(crate) struct Log {
    tx: SyncSender<Entry>,
    dropped: Arc<AtomicU64>,
}

impl Log {
    /// Hands an entry to the logger; counts it as dropped when there is no room.
    pub(crate) fn send(&self, entry: Entry) {
        if self.tx.try_send(entry).is_err() {
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// The last entry, waiting for room (after the real-time loop).
    pub(crate) fn end(&self, success: Option<bool>, goals_done: Option<usize>) {
        let dropped = self.dropped.load(Ordering::Relaxed);
        let _ = self.tx.send(Entry::End {
            success,
            goals_done,
            dropped,
        });
    }
}

/// Entries waiting for the logger at most.
const LOG_QUEUE: usize = 16_384;

/// Creates `path`, writes the header and starts the logger thread. Join the handle once every
/// [`Log`] is dropped: it returns how many entries were written.
///
/// # Errors
/// When the file cannot be created or the thread started.
pub(crate) fn start(path: &Path, header: Header) -> Result<(Log, JoinHandle<Result<u64>>)> {
    let file =
        File::create(path).with_context(|| format!("cannot create the log {}", path.display()))?;
    let (tx, rx) = sync_channel::<Entry>(LOG_QUEUE);
    tx.send(Entry::Header(header))
        .map_err(|_| anyhow!("the log channel closed at once"))?;
    let shown = path.display().to_string();
    let handle = std::thread::Builder::new()
        .name("goalfilter-log".to_owned())
        .spawn(move || write_all(&rx, BufWriter::new(file), &shown))
        .context("cannot start the logger")?;
    Ok((
        Log {
            tx,
            dropped: Arc::new(AtomicU64::new(0)),
        },
        handle,
    ))
}

fn write_all(rx: &Receiver<Entry>, mut out: BufWriter<File>, path: &str) -> Result<u64> {
    let mut written = 0;
    for entry in rx {
        serde_json::to_writer(&mut out, &entry).with_context(|| format!("writing {path}"))?;
        out.write_all(b"\n")
            .with_context(|| format!("writing {path}"))?;
        written += 1;
    }
    out.flush().with_context(|| format!("writing {path}"))?;
    Ok(written)
}

/// The session's parts with every answer and input they give logged to `log`.
pub(crate) fn recorded(
    log: &Log,
    transitions: Box<dyn TransitionJobs>,
    skills: Box<dyn SkillJobs>,
    device: Box<dyn Participant<World> + Send>,
) -> (Box<dyn TransitionJobs>, Box<dyn SkillJobs>, Device) {
    (
        Box::new(RecordingTransitions {
            inner: transitions,
            log: log.clone(),
        }),
        Box::new(RecordingSkills {
            inner: skills,
            log: log.clone(),
        }),
        Box::new(RecordingDevice {
            inner: device,
            log: log.clone(),
        }),
    )
}

/// A device whose every poll is logged.
pub(crate) struct RecordingDevice {
    pub inner: Device,
    pub log: Log,
}

impl InputDevice<World> for RecordingDevice {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn poll(&mut self, view: &DeviceView<'_, World>) -> Option<HumanInput> {
        let input = self.inner.poll(view);
        self.log.send(Entry::Input {
            t_ns: ns(view.now),
            twist: input.map(|i| i.twist.into()),
            input_t_ns: input.map(|i| ns(i.t)),
            gripper: input.map(|i| i.gripper),
            true_goal: self.inner.true_goal().map(ToString::to_string),
        });
        input
    }

    fn finished(&self) -> bool {
        self.inner.finished()
    }
}

impl GroundTruth for RecordingDevice {
    fn succeeded(&self) -> Option<bool> {
        self.inner.succeeded()
    }

    fn goals_done(&self) -> Option<usize> {
        self.inner.goals_done()
    }

    fn true_goal(&self) -> Option<&Goal> {
        self.inner.true_goal()
    }
}

/// Transition jobs whose answers are logged as the session takes them.
pub(crate) struct RecordingTransitions {
    pub inner: Box<dyn TransitionJobs>,
    pub log: Log,
}

impl TransitionJobs for RecordingTransitions {
    fn request(&mut self, request: TransitionRequest) -> Result<u64, Refused> {
        self.inner.request(request)
    }

    fn poll(&mut self, now: Duration) -> Option<TransitionAnswer> {
        let answer = self.inner.poll(now)?;
        let prior = &answer.outcome.set.prior;
        self.log.send(Entry::Transition {
            t_ns: ns(now),
            id: answer.id,
            prior: prior
                .goals()
                .iter()
                .zip(prior.weights())
                .map(|(g, w)| (g.to_string(), *w))
                .collect(),
            coverage: answer.outcome.set.coverage,
            counted: answer.outcome.set.counted,
            latency_ns: ns(answer.latency),
            error: answer.outcome.error.as_ref().map(ToString::to_string),
        });
        Some(answer)
    }

    fn busy(&self) -> bool {
        self.inner.busy()
    }
}

/// Skill jobs whose answers are logged as the session takes them.
pub(crate) struct RecordingSkills {
    pub inner: Box<dyn SkillJobs>,
    pub log: Log,
}

pub(crate) fn plan_records(plan: &Plan) -> Vec<WaypointRecord> {
    plan.waypoints().iter().map(WaypointRecord::from).collect()
}

impl SkillJobs for RecordingSkills {
    fn plan(&mut self, request: PlanRequest) -> Result<(), SkillRefused> {
        self.inner.plan(request)
    }

    fn learn(&mut self, request: LearnRequest) -> Result<(), SkillRefused> {
        self.inner.learn(request)
    }

    fn poll(&mut self, now: Duration) -> Option<SkillAnswer> {
        let answer = self.inner.poll(now)?;
        let t_ns = ns(now);
        self.log.send(match &answer {
            SkillAnswer::Plans {
                plans,
                failures,
                first_failure,
            } => Entry::Plans {
                t_ns,
                plans: plans
                    .iter()
                    .map(|(g, p)| (g.to_string(), p.as_ref().map(plan_records)))
                    .collect(),
                failures: *failures,
                first_failure: first_failure.clone(),
            },
            SkillAnswer::Learnt { goal, outcome } => Entry::Learnt {
                t_ns,
                goal: goal.to_string(),
                version: outcome.as_ref().ok().copied().flatten(),
                error: outcome.as_ref().err().cloned(),
            },
            SkillAnswer::LibraryFailed(e) => Entry::LibraryFailed {
                t_ns,
                error: e.to_string(),
            },
        });
        Some(answer)
    }

    fn pending(&self) -> usize {
        self.inner.pending()
    }
}
