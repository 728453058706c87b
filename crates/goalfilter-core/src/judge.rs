//! Judging goals on perceived state: whether `ACTION(OBJECT)` holds, from what a robot's
//! perception reports step after step — poses, joints, the gripper, what is held — and not from
//! a simulator's internals, so a real robot's backend judges goals the way the simulator does.
//!
//! Some goals are states (`open(oven)`: the joint is open), some are histories (`pour(pot,
//! mug)`: the pot was held tilted over the mug for a second). [`GoalJudge`] watches every
//! perceived state ([`GoalJudge::observe`]) and keeps what the histories need: where each object
//! started, what it was put down on or in, the height it was grasped at, which buttons were
//! pressed, what was poured into and wiped. Its rules and thresholds are the simulator's
//! (`goalfilter-sim`'s effects), stated over perceived objects.

use std::time::Duration;

use nalgebra::{UnitQuaternion, Vector3};

use crate::facts::{ObjectKind, Shape};
use crate::geometry::Pose;
use crate::goal::Goal;
use crate::state::{ObjectState, PerceivedState};

/// The verbs a judge knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Verb {
    /// `pick(o)`: `o` is held and lifted above where it was grasped.
    Pick,
    /// `place(o, t)`: `o` is not held and rests on or in `t`.
    Place,
    /// `open(o)`: `o`'s joint is open (at least `open_fraction` of its range).
    Open,
    /// `close(o)`: `o`'s joint is closed (at most `closed_fraction` of its range).
    Close,
    /// `pour(o, t)`: `o` has been poured into `t`.
    Pour,
    /// `wipe(t)` or `wipe(w, t)`: `t` has been wiped (by `w`, if named).
    Wipe,
    /// `push(o)`: `o` has been pushed at least `push_distance_m` from where it started.
    Push,
    /// `press(o)`: the button `o` has been pressed.
    Press,
    /// `stack(o, t)`: `o` is not held and rests on the rigid object `t`.
    Stack,
}

impl Verb {
    /// Every verb, in a stable order.
    pub const ALL: [Verb; 9] = [
        Verb::Pick,
        Verb::Place,
        Verb::Open,
        Verb::Close,
        Verb::Pour,
        Verb::Wipe,
        Verb::Push,
        Verb::Press,
        Verb::Stack,
    ];

    /// The verb a canonical action names, if the judge knows it.
    pub fn from_action(action: &str) -> Option<Verb> {
        Some(match action {
            "pick" => Verb::Pick,
            "place" => Verb::Place,
            "open" => Verb::Open,
            "close" => Verb::Close,
            "pour" => Verb::Pour,
            "wipe" => Verb::Wipe,
            "push" => Verb::Push,
            "press" => Verb::Press,
            "stack" => Verb::Stack,
            _ => return None,
        })
    }

    /// The action's canonical spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            Verb::Pick => "pick",
            Verb::Place => "place",
            Verb::Open => "open",
            Verb::Close => "close",
            Verb::Pour => "pour",
            Verb::Wipe => "wipe",
            Verb::Push => "push",
            Verb::Press => "press",
            Verb::Stack => "stack",
        }
    }

    /// True for verbs whose goals need a target: `place`, `pour`, `stack`.
    pub fn needs_target(self) -> bool {
        matches!(self, Verb::Place | Verb::Pour | Verb::Stack)
    }
}

/// A predicate's answer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Truth {
    /// The goal is achieved.
    Holds,
    /// The goal is not (yet) achieved.
    DoesNotHold,
    /// The goal cannot be judged, and why.
    Unknown(String),
}

/// What an object rests on or in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Support {
    /// On the top of the object at this index of the perceived objects.
    On(usize),
    /// Inside the (open) container at this index.
    In(usize),
    /// Nothing known (held, or on the floor).
    #[default]
    None,
}

/// The thresholds of the judgement. Defaults are the simulator's (`goalfilter_sim::SimConfig`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JudgeConfig {
    /// Lifting an object this far above where it was grasped achieves `pick`. Default 5 cm.
    pub lift_height_m: f64,
    /// Pushing an object this far from where it started achieves `push`. Default 0.1 m.
    pub push_distance_m: f64,
    /// Pressing the end effector this far into a button presses it. Default 1 cm.
    pub press_depth_m: f64,
    /// A held pourable tilted at least this far pours. Default 60°.
    pub pour_tilt_rad: f64,
    /// Pouring this long over a container fills it. Default 1 s.
    pub pour_duration: Duration,
    /// A held wiper this close above a surface wipes it. Default 3 cm.
    pub wipe_height_m: f64,
    /// Wiping this far (horizontal path) cleans a surface. Default 0.3 m.
    pub wipe_length_m: f64,
    /// A joint this far open (share of its range) counts as open. Default 0.7.
    pub open_fraction: f64,
    /// A joint at most this far open counts as closed. Default 0.05.
    pub closed_fraction: f64,
}

impl Default for JudgeConfig {
    fn default() -> Self {
        Self {
            lift_height_m: 0.05,
            push_distance_m: 0.1,
            press_depth_m: 0.01,
            pour_tilt_rad: 60f64.to_radians(),
            pour_duration: Duration::from_secs(1),
            wipe_height_m: 0.03,
            wipe_length_m: 0.3,
            open_fraction: 0.7,
            closed_fraction: 0.05,
        }
    }
}

/// Thickness of a container's floor.
pub const FLOOR_M: f64 = 0.01;
/// How far outside a container's rim a pour still lands.
pub const POUR_MARGIN_M: f64 = 0.05;
/// How far a released object may rise onto the support under it.
pub const SETTLE_RISE_M: f64 = 0.02;

/// What the judge keeps of one object.
#[derive(Debug, Clone, Default)]
struct Kept {
    start_m: Vector3<f64>,
    support: Support,
    grasped_bottom_z_m: f64,
    pressed: bool,
    poured_into: Vec<usize>,
    wiped: Vec<usize>,
}

/// Watches perceived states and judges goals on them (see the module's documentation).
#[derive(Debug, Clone, Default)]
pub struct GoalJudge {
    cfg: JudgeConfig,
    kept: Vec<Kept>,
    last: Option<PerceivedState>,
    pouring: Option<(usize, f64)>,
    wiping: Option<(usize, f64)>,
}

impl GoalJudge {
    /// A judge with `cfg` that has seen nothing yet.
    pub fn new(cfg: JudgeConfig) -> Self {
        Self {
            cfg,
            ..Self::default()
        }
    }

    /// Takes in the state perceived `dt` after the last one (the first call: the scene as it
    /// starts).
    pub fn observe(&mut self, now: &PerceivedState, dt: Duration) {
        let Some(last) = self.last.take() else {
            self.start(now);
            self.last = Some(now.clone());
            return;
        };
        if last.objects.len() != now.objects.len()
            || last
                .objects
                .iter()
                .zip(&now.objects)
                .any(|(a, b)| a.id != b.id)
        {
            // A different scene: start over.
            self.start(now);
            self.last = Some(now.clone());
            return;
        }
        self.hold_and_release(&last, now);
        self.pushed(&last, now);
        self.press(now);
        self.pour(now, dt.as_secs_f64());
        self.wipe(&last, now);
        let mut last = last;
        last.clone_from(now);
        self.last = Some(last);
    }

    fn start(&mut self, now: &PerceivedState) {
        self.pouring = None;
        self.wiping = None;
        self.kept = now
            .objects
            .iter()
            .map(|o| Kept {
                start_m: o.world_from_object.position_m,
                ..Kept::default()
            })
            .collect();
        for i in 0..now.objects.len() {
            if now.objects[i].kind == ObjectKind::Rigid {
                self.kept[i].support =
                    support_below(now, i, None, SETTLE_RISE_M).map_or(Support::None, |(s, _)| s);
            }
        }
    }

    fn hold_and_release(&mut self, last: &PerceivedState, now: &PerceivedState) {
        if last.held == now.held {
            return;
        }
        if let Some(i) = held_index(last) {
            // Let go: it settles from where it was, onto what is under it.
            let at = last.objects[i].world_from_object;
            self.kept[i].support =
                support_below(now, i, Some(at), SETTLE_RISE_M).map_or(Support::None, |(s, _)| s);
        }
        if let Some(i) = held_index(now) {
            self.kept[i].grasped_bottom_z_m = bottom_z(&now.objects[i]);
            // In the hand it rests on nothing.
            self.kept[i].support = Support::None;
        }
    }

    /// An object that moved while nobody held it was pushed: off its support, it settles.
    fn pushed(&mut self, last: &PerceivedState, now: &PerceivedState) {
        let held = held_index(now);
        for i in 0..now.objects.len() {
            let (before, after) = (&last.objects[i], &now.objects[i]);
            if Some(i) == held
                || held_index(last) == Some(i)
                || before.world_from_object.position_m.xy()
                    == after.world_from_object.position_m.xy()
            {
                continue;
            }
            // Contents ride in a drawer as it slides; that is no push.
            let joint_value = |s: &PerceivedState, j: usize| s.objects[j].joint.map(|q| q.value);
            if matches!(self.kept[i].support,
                Support::In(j) if joint_value(last, j) != joint_value(now, j))
            {
                continue;
            }
            let centre = after.world_from_object.position_m;
            let supported = match self.kept[i].support {
                Support::On(j) | Support::In(j) => {
                    footprint_contains(&now.objects[j], &centre, 0.0)
                }
                Support::None => false,
            };
            if !supported {
                let mut at = after.world_from_object;
                at.position_m.z = before.world_from_object.position_m.z;
                self.kept[i].support = support_below(now, i, Some(at), SETTLE_RISE_M)
                    .map_or(Support::None, |(s, _)| s);
            }
        }
    }

    fn press(&mut self, now: &PerceivedState) {
        let ee = now.robot.world_from_ee.position_m;
        let depth = self.cfg.press_depth_m;
        for (o, kept) in now.objects.iter().zip(&mut self.kept) {
            if o.affordances.button
                && footprint_contains(o, &ee, 0.0)
                && ee.z <= top_z(o) - depth
                && ee.z >= bottom_z(o)
            {
                kept.pressed = true;
            }
        }
    }

    fn pour(&mut self, now: &PerceivedState, dt_s: f64) {
        let Some(i) = held_index(now) else {
            self.pouring = None;
            return;
        };
        if !now.objects[i].affordances.pourable {
            return;
        }
        let pose = now.objects[i].world_from_object;
        let target = (tilt_rad(&pose.orientation) >= self.cfg.pour_tilt_rad)
            .then(|| {
                now.objects.iter().enumerate().position(|(j, o)| {
                    j != i
                        && o.affordances.container
                        && footprint_contains(o, &pose.position_m, POUR_MARGIN_M)
                        && pose.position_m.z > top_z(o) - POUR_MARGIN_M
                })
            })
            .flatten();
        let Some(j) = target else {
            self.pouring = None;
            return;
        };
        let so_far = match self.pouring {
            Some((k, s)) if k == j => s + dt_s,
            _ => dt_s,
        };
        self.pouring = Some((j, so_far));
        if so_far >= self.cfg.pour_duration.as_secs_f64() && !self.kept[i].poured_into.contains(&j)
        {
            self.kept[i].poured_into.push(j);
        }
    }

    fn wipe(&mut self, last: &PerceivedState, now: &PerceivedState) {
        let Some(i) = held_index(now) else {
            self.wiping = None;
            return;
        };
        let wiper = &now.objects[i];
        if !wiper.affordances.wiper {
            return;
        }
        let bottom = bottom_z(wiper);
        let centre = wiper.world_from_object.position_m;
        let mut surface: Option<(usize, f64)> = None;
        for (j, o) in now.objects.iter().enumerate() {
            let gap = (bottom - top_z(o)).abs();
            if j != i
                && o.affordances.surface
                && gap <= self.cfg.wipe_height_m
                && footprint_contains(o, &centre, 0.0)
                && surface.is_none_or(|(_, g)| gap < g)
            {
                surface = Some((j, gap));
            }
        }
        let Some((j, _)) = surface else {
            self.wiping = None;
            return;
        };
        let stroke = (now.robot.world_from_ee.position_m - last.robot.world_from_ee.position_m)
            .xy()
            .norm();
        let so_far = match self.wiping {
            Some((k, m)) if k == j => m + stroke,
            _ => stroke,
        };
        self.wiping = Some((j, so_far));
        if so_far >= self.cfg.wipe_length_m && !self.kept[i].wiped.contains(&j) {
            self.kept[i].wiped.push(j);
        }
    }

    /// The thresholds it judges by.
    pub fn config(&self) -> &JudgeConfig {
        &self.cfg
    }

    /// What the object at `index` rests on or in, as far as the judge has seen.
    pub fn support(&self, index: usize) -> Support {
        self.kept.get(index).map_or(Support::None, |k| k.support)
    }

    /// Whether `goal` holds in `now`, the state last observed.
    pub fn evaluate(&self, now: &PerceivedState, goal: &Goal) -> Truth {
        let (verb, i, target) =
            match resolve(goal, |id| now.objects.iter().position(|o| &o.id == id)) {
                Ok(resolved) => resolved,
                Err(unknown) => return unknown,
            };
        let (Some(kept), object) = (self.kept.get(i), &now.objects[i]) else {
            return Truth::Unknown("the judge has seen no state yet".to_owned());
        };
        let held = held_index(now) == Some(i);
        let t = target.unwrap_or(usize::MAX);
        let fraction = object
            .joint
            .map(|j| ((j.value - j.lower) / (j.upper - j.lower)).clamp(0.0, 1.0));
        let holds = match verb {
            Verb::Pick => {
                held && bottom_z(object) - kept.grasped_bottom_z_m >= self.cfg.lift_height_m
            }
            Verb::Place => {
                !held && matches!(kept.support, Support::On(s) | Support::In(s) if s == t)
            }
            Verb::Stack => {
                !held
                    && kept.support == Support::On(t)
                    && now
                        .objects
                        .get(t)
                        .is_some_and(|o| o.kind == ObjectKind::Rigid)
            }
            Verb::Open => match fraction {
                Some(f) => f >= self.cfg.open_fraction,
                None => return Truth::Unknown(format!("{} has no joint to open", goal.object)),
            },
            Verb::Close => match fraction {
                Some(f) => f <= self.cfg.closed_fraction,
                None => return Truth::Unknown(format!("{} has no joint to close", goal.object)),
            },
            Verb::Pour => kept.poured_into.contains(&t),
            Verb::Wipe => match target {
                Some(surface) => kept.wiped.contains(&surface),
                None => self.kept.iter().any(|k| k.wiped.contains(&i)),
            },
            Verb::Push => {
                let moved = object.world_from_object.position_m - kept.start_m;
                moved.xy().norm() >= self.cfg.push_distance_m
            }
            Verb::Press => {
                if !object.affordances.button {
                    return Truth::Unknown(format!("{} is not a button", goal.object));
                }
                kept.pressed
            }
        };
        if holds {
            Truth::Holds
        } else {
            Truth::DoesNotHold
        }
    }
}

/// A goal's verb, and the indices of its object and target as `find` gives them; a goal that
/// cannot be judged (a verb with no predicate, an object not in the scene, a verb that needs a
/// target without one) is the [`Truth::Unknown`] that says why.
///
/// # Errors
/// The [`Truth::Unknown`] for a goal that cannot be judged.
pub fn resolve(
    goal: &Goal,
    find: impl Fn(&crate::goal::ObjectId) -> Option<usize>,
) -> std::result::Result<(Verb, usize, Option<usize>), Truth> {
    let Some(verb) = Verb::from_action(goal.action.as_str()) else {
        return Err(Truth::Unknown(format!(
            "no predicate for the verb {:?}",
            goal.action.as_str()
        )));
    };
    let missing = |id: &crate::goal::ObjectId| {
        Truth::Unknown(format!("no object {:?} in the scene", id.as_str()))
    };
    let object = find(&goal.object).ok_or_else(|| missing(&goal.object))?;
    let target = match &goal.target {
        Some(t) => Some(find(t).ok_or_else(|| missing(t))?),
        None if verb.needs_target() => {
            return Err(Truth::Unknown(format!(
                "{goal} needs a target, e.g. {}({}, TARGET)",
                verb.as_str(),
                goal.object
            )));
        }
        None => None,
    };
    Ok((verb, object, target))
}

/// The index of the held object.
fn held_index(state: &PerceivedState) -> Option<usize> {
    let held = state.held.as_ref()?;
    state.objects.iter().position(|o| &o.id == held)
}

/// Top of an upright object.
pub fn top_z(o: &ObjectState) -> f64 {
    o.world_from_object.position_m.z + o.size_m.z / 2.0
}

/// Bottom of an upright object.
pub fn bottom_z(o: &ObjectState) -> f64 {
    o.world_from_object.position_m.z - o.size_m.z / 2.0
}

/// True when the point's horizontal position lies over the object's footprint, grown by
/// `margin_m` on every side.
pub fn footprint_contains(o: &ObjectState, point_m: &Vector3<f64>, margin_m: f64) -> bool {
    let pose = &o.world_from_object;
    let local = pose.orientation.inverse() * (point_m - pose.position_m);
    let half = o.size_m / 2.0;
    match o.shape {
        Shape::Box => local.x.abs() <= half.x + margin_m && local.y.abs() <= half.y + margin_m,
        Shape::Cylinder => local.xy().norm() <= half.x + margin_m,
    }
}

/// How far an orientation is tilted from upright, radians.
pub fn tilt_rad(orientation: &UnitQuaternion<f64>) -> f64 {
    (orientation * Vector3::z()).z.clamp(-1.0, 1.0).acos()
}

/// The support the object at `i` would come to rest on if dropped from `at` (default: where it
/// is): the highest surface top or open container floor under its centre whose resting height
/// is at most `rise_m` above its centre, or a surface (not a container) whose top is below its
/// centre however deep it went in. The held object is not a support. Returns the support and
/// the resting centre height.
pub fn support_below(
    state: &PerceivedState,
    i: usize,
    at: Option<Pose>,
    rise_m: f64,
) -> Option<(Support, f64)> {
    let object = state.objects.get(i)?;
    let centre = at.unwrap_or(object.world_from_object).position_m;
    let half_z = object.size_m.z / 2.0;
    let held = held_index(state);
    let mut best: Option<(Support, f64)> = None;
    for (j, other) in state.objects.iter().enumerate() {
        if j == i || Some(j) == held || !footprint_contains(other, &centre, 0.0) {
            continue;
        }
        let open = other.joint.is_none_or(|joint| {
            ((joint.value - joint.lower) / (joint.upper - joint.lower)).clamp(0.0, 1.0) >= 0.5
        });
        let mut consider = |support: Support, z: f64, reach: bool| {
            if (reach || z <= centre.z + rise_m) && best.is_none_or(|(_, b)| z > b) {
                best = Some((support, z));
            }
        };
        if other.affordances.container && open {
            consider(Support::In(j), bottom_z(other) + FLOOR_M + half_z, false);
        }
        if other.affordances.surface {
            let top = top_z(other);
            let sunk_in = top <= centre.z && !other.affordances.container;
            consider(Support::On(j), top + half_z, sunk_in);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::facts::Affordances;
    use crate::goal::ObjectId;

    fn goal(text: &str) -> Goal {
        text.parse().unwrap()
    }

    /// A box on a table; the hand above the box.
    fn scene() -> PerceivedState {
        let mut table = ObjectState::at(
            ObjectId::new("table"),
            Pose::from_position_m(0.5, 0.0, -0.01),
        );
        table.kind = ObjectKind::Fixture;
        table.size_m = Vector3::new(1.0, 1.0, 0.02);
        table.affordances = Affordances {
            surface: true,
            ..Affordances::default()
        };
        let mut block = ObjectState::at(
            ObjectId::new("block"),
            Pose::from_position_m(0.5, 0.0, 0.025),
        );
        block.size_m = Vector3::new(0.05, 0.05, 0.05);
        block.affordances.graspable = true;
        let mut state = PerceivedState {
            objects: vec![table, block],
            ..PerceivedState::default()
        };
        state.robot.world_from_ee = Pose::from_position_m(0.5, 0.0, 0.3);
        state
    }

    #[test]
    fn what_cannot_be_judged_says_why() {
        let mut judge = GoalJudge::new(JudgeConfig::default());
        let state = scene();
        assert!(matches!(
            judge.evaluate(&state, &goal("pick(block)")),
            Truth::Unknown(_)
        ));
        judge.observe(&state, Duration::ZERO);
        for text in [
            "fly(block)",
            "pick(kite)",
            "place(block)",
            "open(block)",
            "press(block)",
        ] {
            assert!(
                matches!(judge.evaluate(&state, &goal(text)), Truth::Unknown(_)),
                "{text}"
            );
        }
        assert_eq!(judge.support(1), Support::On(0));
        assert_eq!(
            judge.evaluate(&state, &goal("place(block, table)")),
            Truth::Holds
        );
    }

    #[test]
    fn a_block_picked_and_lifted_is_picked_and_one_put_down_is_placed() {
        let mut judge = GoalJudge::new(JudgeConfig::default());
        let mut state = scene();
        judge.observe(&state, Duration::ZERO);
        let dt = Duration::from_millis(10);
        state.held = Some(ObjectId::new("block"));
        judge.observe(&state, dt);
        assert_eq!(
            judge.evaluate(&state, &goal("pick(block)")),
            Truth::DoesNotHold
        );
        state.objects[1].world_from_object.position_m.z += 0.06;
        judge.observe(&state, dt);
        assert_eq!(judge.evaluate(&state, &goal("pick(block)")), Truth::Holds);
        assert_eq!(
            judge.evaluate(&state, &goal("place(block, table)")),
            Truth::DoesNotHold,
            "held, it is not placed"
        );
        // Let go 6 cm up: it falls onto the table (its pose as a perception reports it after).
        state.held = None;
        state.objects[1].world_from_object.position_m.z = 0.025;
        judge.observe(&state, dt);
        assert_eq!(
            judge.evaluate(&state, &goal("place(block, table)")),
            Truth::Holds
        );
        assert_eq!(
            judge.evaluate(&state, &goal("push(block)")),
            Truth::DoesNotHold
        );
        state.objects[1].world_from_object.position_m.x += 0.12;
        judge.observe(&state, dt);
        assert_eq!(judge.evaluate(&state, &goal("push(block)")), Truth::Holds);
    }
}
