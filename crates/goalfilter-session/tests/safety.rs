//! The safety layer, by property: whatever comes in, what goes out is finite and within the
//! limits; what is already within the limits passes unchanged; and the staleness rules do what
//! DESIGN.md §7 says.

use std::time::Duration;

use goalfilter_core::{Gripper, Pose, RobotCommand, Twist};
use goalfilter_session::safety::{Freshness, SafetyFault, SafetyLayer, SafetyLimits};
use nalgebra::Vector3;
use proptest::prelude::*;

const DT: Duration = Duration::from_millis(10);

fn limits() -> SafetyLimits {
    SafetyLimits {
        workspace_min_m: Vector3::new(0.0, -0.5, 0.0),
        workspace_max_m: Vector3::new(0.8, 0.5, 0.6),
        ..SafetyLimits::default()
    }
}

fn fresh() -> Freshness {
    Freshness {
        input_age: Duration::ZERO,
        state_age: Duration::ZERO,
    }
}

fn any_number() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -5.0..5.0f64,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(1e300),
        1 => Just(f64::MIN_POSITIVE / 2.0),
    ]
}

fn any_twist() -> impl Strategy<Value = Twist> {
    proptest::array::uniform6(any_number()).prop_map(|v| Twist {
        linear_m_per_s: Vector3::new(v[0], v[1], v[2]),
        angular_rad_per_s: Vector3::new(v[3], v[4], v[5]),
    })
}

fn command(twist: Twist) -> RobotCommand {
    RobotCommand {
        twist,
        gripper: Gripper::Open,
    }
}

proptest! {
    #[test]
    fn whatever_comes_in_goes_out_finite_and_within_limits(
        twists in proptest::collection::vec(any_twist(), 1..60),
        ages_ms in proptest::collection::vec(0u64..400, 1..60),
    ) {
        let l = limits();
        let mut layer = SafetyLayer::new(l);
        let mut previous = Twist::ZERO;
        let ee = Pose::from_position_m(0.4, 0.0, 0.3);
        for (k, twist) in twists.iter().enumerate() {
            let age = Duration::from_millis(ages_ms[k % ages_ms.len()]);
            let out = layer.filter(&command(*twist), &ee, Freshness { input_age: age, state_age: Duration::ZERO }, DT).twist;
            let v = out.linear_m_per_s;
            let w = out.angular_rad_per_s;
            prop_assert!(v.iter().chain(w.iter()).all(|c| c.is_finite()));
            prop_assert!(v.norm() <= l.max_speed_m_per_s + 1e-12);
            prop_assert!(w.norm() <= l.max_angular_speed_rad_per_s + 1e-12);
            let stopped = v == Vector3::zeros() && w == Vector3::zeros();
            if !stopped {
                prop_assert!((v - previous.linear_m_per_s).norm() <= l.max_accel_m_per_s2 * 0.01 + 1e-12);
            }
            if age >= l.input_stop_after {
                prop_assert!(stopped);
            }
            previous = out;
        }
    }

    #[test]
    fn commands_within_the_limits_pass_unchanged(
        steps in proptest::collection::vec(proptest::array::uniform3(-0.011..0.011f64), 1..80),
    ) {
        // A smooth command: every change within a_max·dt = 2 cm/s per 10 ms (at most 1.9), speeds below
        // the limit, the arm in the middle of the workspace.
        let mut layer = SafetyLayer::new(limits());
        let ee = Pose::from_position_m(0.4, 0.0, 0.3);
        let mut v = Vector3::zeros();
        for d in steps {
            let next = v + Vector3::from(d);
            if next.norm() < 0.2 { v = next; }
            let twist = Twist { linear_m_per_s: v, angular_rad_per_s: Vector3::zeros() };
            let out = layer.filter(&command(twist), &ee, fresh(), DT);
            prop_assert_eq!(out.twist, twist);
            prop_assert_eq!(layer.fault, None);
        }
    }
}

#[test]
fn stale_input_fades_then_stops_and_stale_state_stops_at_once() {
    let mut layer = SafetyLayer::new(SafetyLimits::default());
    let ee = Pose::from_position_m(0.4, 0.0, 0.3);
    let slow = command(Twist::linear(0.01, 0.0, 0.0));
    let at = |layer: &mut SafetyLayer, input_ms: u64, state_ms: u64| {
        layer
            .filter(
                &slow,
                &ee,
                Freshness {
                    input_age: Duration::from_millis(input_ms),
                    state_age: Duration::from_millis(state_ms),
                },
                DT,
            )
            .twist
            .linear_m_per_s
            .x
    };
    assert_eq!(at(&mut layer, 50, 0), 0.01);
    assert_eq!(layer.fault, None);
    assert!(
        (at(&mut layer, 150, 0) - 0.005).abs() < 1e-12,
        "half way: half speed"
    );
    assert_eq!(layer.fault, Some(SafetyFault::StaleInput));
    assert_eq!(at(&mut layer, 200, 0), 0.0);
    assert_eq!(at(&mut layer, 10, 0), 0.01);
    assert_eq!(at(&mut layer, 10, 21), 0.0);
    assert_eq!(layer.fault, Some(SafetyFault::StaleState));
}

#[test]
fn nan_gives_zero_and_a_fault_and_the_workspace_clips_outward_motion() {
    let mut layer = SafetyLayer::new(limits());
    let ee = Pose::from_position_m(0.8, 0.0, 0.3);
    let nan = command(Twist::linear(f64::NAN, 0.0, 0.0));
    let out = layer.filter(&nan, &ee, fresh(), DT);
    assert_eq!(out.twist, Twist::ZERO);
    assert_eq!(layer.fault, Some(SafetyFault::NotFinite));
    // At the +x wall: +x is clipped, the rest (within the acceleration limit) passes.
    let out = layer.filter(&command(Twist::linear(0.01, 0.01, 0.0)), &ee, fresh(), DT);
    assert_eq!(out.twist.linear_m_per_s, Vector3::new(0.0, 0.01, 0.0));
    let back = layer.filter(&command(Twist::linear(-0.01, 0.01, 0.0)), &ee, fresh(), DT);
    assert_eq!(back.twist.linear_m_per_s, Vector3::new(-0.01, 0.01, 0.0));
}
