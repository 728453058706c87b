//! The loop over lanes against the reference tracker: the same actions, waypoints, averages
//! and alignments, particle by particle, on moving objects, a gripper that opens and closes,
//! a hand that lands on waypoints, and plans the loop cannot take (orientations, boxes).

use nalgebra::{UnitQuaternion, Vector3};

use super::*;
use crate::geometry::Pose;
use crate::goal::ObjectId;
use crate::input::Gripper;
use crate::plan::{Frame, Plan, Waypoint};
use crate::state::ObjectState;
use crate::{CosineSubspace, Goal};

/// A small deterministic generator (xorshift64*), so the test needs no seed file.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

fn objects(rng: &mut Rng) -> Vec<ObjectState> {
    (0..4)
        .map(|i| {
            ObjectState::at(
                ObjectId::new(format!("o{i}")),
                Pose::from_position_yaw(
                    Vector3::new(rng.range(0.2, 0.8), rng.range(-0.4, 0.4), 0.05),
                    rng.range(-3.0, 3.0),
                ),
            )
        })
        .collect()
}

/// Twelve particles (their kinds turned by `shift`): straight lines, point plans in object and
/// world frames with grasps (one placing in another object's frame), a plan with an orientation
/// and one with a box (both the slow path), a goal not perceived.
fn trackers(objects: &[ObjectState], shift: usize) -> (Vec<PlanTracker>, Vec<Goal>) {
    let mut trackers = Vec::new();
    let mut goals = Vec::new();
    for i in 0..12 {
        let object = &objects[i % objects.len()];
        let in_frame = |x, y, z| Waypoint {
            frame: Frame::Object(object.id.clone()),
            tolerance_m: 0.02,
            ..Waypoint::world(x, y, z)
        };
        // A place: its waypoints after the grasp are in another object's frame, which moves
        // while the hand heads for the grasp.
        let on_other = |x, y, z| Waypoint {
            frame: Frame::Object(objects[(i + 1) % objects.len()].id.clone()),
            tolerance_m: 0.02,
            ..Waypoint::world(x, y, z)
        };
        let grasp = Waypoint {
            gripper: Some(Gripper::Closed),
            ..in_frame(0.0, 0.0, 0.0)
        };
        let plan = match (i + 6 - shift % 6) % 6 {
            0 => None,
            1 => Some(vec![
                in_frame(0.0, 0.0, 0.1),
                grasp,
                Waypoint::world(0.5, 0.0, 0.3),
                Waypoint::world(0.5, 0.1, 0.3),
            ]),
            2 => Some(vec![
                in_frame(0.0, 0.0, 0.1),
                grasp,
                on_other(0.0, 0.0, 0.1),
                on_other(0.0, 0.0, 0.02),
            ]),
            // Its last waypoint turns the hand, which never gets there: it stays.
            3 => Some(vec![
                Waypoint::world(0.5, 0.0, 0.3),
                Waypoint {
                    orientation: Some(UnitQuaternion::from_euler_angles(0.3, 0.0, 0.0)),
                    ..in_frame(0.0, 0.0, 0.1)
                },
            ]),
            4 => Some(vec![
                in_frame(0.05, 0.0, 0.05),
                Waypoint {
                    extent_m: Vector3::new(0.1, 0.05, 0.0),
                    ..Waypoint::world(0.5, 0.0, 0.02)
                },
            ]),
            _ => Some(vec![in_frame(0.0, 0.0, 0.08)]),
        };
        let mut tracker = PlanTracker::new();
        tracker.set_plan(plan.map(|w| Plan::new(w).unwrap()));
        trackers.push(tracker);
        let name = if i == 11 { "ghost" } else { object.id.as_str() };
        goals.push(Goal::new("pick", name));
    }
    (trackers, goals)
}

/// The hand wanders and now and then jumps onto a particle's target; the gripper opens and
/// closes; the objects creep.
fn wander(
    rng: &mut Rng,
    tick: usize,
    state: &mut PerceivedState,
    fast: &mut [PlanTracker],
    goals: &[Goal],
) {
    // The hand wanders; now and then it jumps onto a particle's target.
    let ee = &mut state.robot.world_from_ee.position_m;
    *ee += Vector3::new(
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
    ) * 0.004;
    *ee = ee.map(|v| v.clamp(-0.2, 1.0));
    if tick.is_multiple_of(7) {
        let k = tick % goals.len();
        let aim = fast[k].aim(
            state,
            goals[k].destination(),
            &TrackerConfig::default(),
            false,
        );
        if let Aim::Waypoint(aim) = aim {
            state.robot.world_from_ee.position_m = aim.target_m;
        }
    }
    if tick.is_multiple_of(211) {
        state.robot.gripper = match state.robot.gripper {
            Gripper::Open => Gripper::Closed,
            Gripper::Closed => Gripper::Open,
        };
    }
    if tick.is_multiple_of(5) {
        let o = &mut state.objects[tick % 4];
        o.world_from_object.position_m.x += rng.range(-0.01, 0.01);
    }
}

#[test]
fn the_loop_gives_the_reference_trackers_numbers() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut state = PerceivedState {
        objects: objects(&mut rng),
        ..PerceivedState::default()
    };
    let (mut fast, goals) = trackers(&state.objects, 0);
    let mut reference = fast.clone();
    let cfg = TrackerConfig::default();
    let mut lanes = Lanes::new(goals.len());
    let mut means = vec![Twist::ZERO; goals.len()];
    let (mut recomputed, mut held, mut advanced, mut turned) = (0, 0, 0, 0);
    for tick in 0..3000 {
        wander(&mut rng, tick, &mut state, &mut fast, &goals);
        if tick.is_multiple_of(150) {
            // New plans from their first waypoints (a new goal set's skills), each particle
            // another kind of plan than before.
            let (again, _) = trackers(&state.objects, tick / 150);
            fast.clone_from(&again);
            reference = again;
            // As `Controller::set_plan` does for each plan it gives.
            for k in 0..goals.len() {
                lanes.forget_aim(k);
            }
        }
        let input = Twist::linear(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), 0.1);
        let direction = InputDirection::new(&input, CosineSubspace::Linear).unwrap();
        let step = if tick.is_multiple_of(500) { 1.0 } else { 0.002 };
        let steer = SteerInput {
            ee_m: state.robot.world_from_ee.position_m,
            tracker: &cfg,
            step,
            scoring: Scoring::Toward(&direction),
        };
        lanes.gather(&mut fast, &goals, &state, &cfg);
        lanes.steer(&steer);
        recomputed += lanes.recompute.iter().filter(|r| **r).count();
        lanes.recompute(&mut fast, &goals, &state, &steer);
        turned += (0..goals.len())
            .filter(|&k| lanes.a_r(k).angular_rad_per_s != Vector3::zeros())
            .count();
        for k in 0..goals.len() {
            let before = reference[k].current_waypoint();
            let a_r = reference[k].assistive_action(&state, goals[k].destination(), &cfg);
            advanced += usize::from(reference[k].current_waypoint() != before);
            let holds = reference[k].holds_position();
            held += usize::from(holds);
            let evidence = if holds {
                Twist {
                    linear_m_per_s: Vector3::zeros(),
                    ..a_r
                }
            } else {
                a_r
            };
            means[k] = if step >= 1.0 || means[k] == Twist::ZERO {
                evidence
            } else {
                means[k].scaled(1.0 - step).plus(&evidence.scaled(step))
            };
            let at = format!("tick {tick}, particle {k}");
            assert_eq!(lanes.a_r(k), a_r, "{at}");
            assert_eq!(lanes.holds[k], holds, "{at}");
            assert_eq!(
                fast[k].current_waypoint(),
                reference[k].current_waypoint(),
                "{at}"
            );
            assert_eq!(lanes.mean(k), means[k], "{at}");
            let close = |a: f64, b: Option<f64>| match b {
                Some(b) => (a - b).abs() <= 1e-12,
                None => a.is_nan(),
            };
            let cos = direction.cosine(&a_r);
            assert!(close(lanes.cos[k], cos), "{at}: {} {cos:?}", lanes.cos[k]);
            let evidence_cos = direction.cosine(&means[k]);
            assert!(
                close(lanes.evidence_cos[k], evidence_cos),
                "{at}: {} {evidence_cos:?}",
                lanes.evidence_cos[k]
            );
        }
    }
    // The run went where it had to: waypoints reached and passed, hands held, slow paths,
    // hands turned.
    assert!(advanced > 200, "{advanced} waypoints advanced");
    assert!(held > 200, "{held} ticks holding position");
    assert!(turned > 1000, "{turned} actions that turn the hand");
    assert!(recomputed > 3000, "{recomputed} particles recomputed");
}

#[test]
fn a_kept_aim_is_asked_for_again_when_either_frame_moves() {
    let mut rng = Rng(7);
    let mut state = PerceivedState {
        objects: objects(&mut rng),
        ..PerceivedState::default()
    };
    state.robot.gripper = Gripper::Closed;
    let [a, b] = [0, 1].map(|i| Frame::Object(state.objects[i].id.clone()));
    let point = |frame: &Frame, z| Waypoint {
        frame: frame.clone(),
        ..Waypoint::world(0.0, 0.0, z)
    };
    // Approach and grasp in A's frame, then a place in B's.
    let plan = Plan::new(vec![point(&a, 0.1), point(&a, 0.0), point(&b, 0.1)]).unwrap();
    let goals = vec![Goal::new("pick", "o0")];
    let mut trackers = vec![PlanTracker::new()];
    trackers[0].set_plan(Some(plan));
    let cfg = TrackerConfig::default();
    let mut lanes = Lanes::new(1);
    let gather = |lanes: &mut Lanes, state: &PerceivedState, trackers: &mut [PlanTracker]| {
        lanes.gather(trackers, &goals, state, &cfg);
        lanes.stale[0]
    };
    assert!(
        gather(&mut lanes, &state, &mut trackers),
        "the first aim is the tracker's"
    );
    assert!(
        !gather(&mut lanes, &state, &mut trackers),
        "nothing moved: the aim is kept"
    );
    // At the approach the next waypoint is in the same frame: one check covers both.
    assert_eq!(lanes.frames[0][1], FrameCheck::WORLD);
    state.objects[0].world_from_object.position_m.x += 0.01;
    assert!(gather(&mut lanes, &state, &mut trackers), "A moved");
    assert!(!gather(&mut lanes, &state, &mut trackers));
    // At the grasp the next waypoint is in B's frame, and B is checked too.
    trackers[0] = {
        let mut t = trackers[0].clone();
        let ee = state.robot.world_from_ee.position_m;
        state.robot.world_from_ee.position_m = lanes.target_m.get(0);
        let _ = t.assistive_action(&state, &goals[0].object, &cfg);
        state.robot.world_from_ee.position_m = ee;
        t
    };
    assert_eq!(trackers[0].current_waypoint(), 1);
    lanes.forget_aim(0);
    assert!(gather(&mut lanes, &state, &mut trackers));
    assert!(!gather(&mut lanes, &state, &mut trackers));
    state.objects[1].world_from_object.position_m.y += 0.01;
    assert!(gather(&mut lanes, &state, &mut trackers), "B moved");
    assert!(!gather(&mut lanes, &state, &mut trackers));
    state.robot.gripper = Gripper::Open;
    assert!(
        gather(&mut lanes, &state, &mut trackers),
        "the gripper changed"
    );
}
