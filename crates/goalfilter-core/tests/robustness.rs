//! Property: no float — NaN and ±∞ included — makes the tick panic or command a non-finite value,
//! and the belief stays a probability distribution.

use std::time::Duration;

use goalfilter_core::workload::Workload;
use goalfilter_core::{Config, Gripper, HumanInput, Twist};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use proptest::prelude::*;

/// Any f64 at all, with the awkward ones made common.
fn any_float() -> impl Strategy<Value = f64> {
    prop_oneof![
        3 => -1.0..1.0f64,
        1 => proptest::num::f64::ANY,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(0.0),
        1 => Just(1e300),
        1 => Just(f64::MIN_POSITIVE / 4.0),
    ]
}

fn vector() -> impl Strategy<Value = Vector3<f64>> {
    (any_float(), any_float(), any_float()).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

#[derive(Debug, Clone)]
struct Step {
    dt_ms: i32,
    linear: Vector3<f64>,
    angular: Vector3<f64>,
    closed: bool,
    ee: Option<(Vector3<f64>, [f64; 4])>,
    object: Option<(usize, Vector3<f64>)>,
}

fn step() -> impl Strategy<Value = Step> {
    (
        -50..200i32,
        vector(),
        vector(),
        any::<bool>(),
        proptest::option::of((
            vector(),
            [any_float(), any_float(), any_float(), any_float()],
        )),
        proptest::option::of((0..8usize, vector())),
    )
        .prop_map(|(dt_ms, linear, angular, closed, ee, object)| Step {
            dt_ms,
            linear,
            angular,
            closed,
            ee,
            object,
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn any_floats_give_finite_commands(steps in proptest::collection::vec(step(), 1..60)) {
        let mut w = Workload::ring(8, Duration::from_millis(10), Config::default()).unwrap();
        let mut t_ms: i64 = 1_000;
        for s in steps {
            t_ms = (t_ms + i64::from(s.dt_ms)).max(0);
            if let Some((p, q)) = s.ee {
                w.state.robot.world_from_ee.position_m = p;
                w.state.robot.world_from_ee.orientation =
                    UnitQuaternion::new_unchecked(Quaternion::new(q[0], q[1], q[2], q[3]));
            }
            if let Some((i, p)) = s.object {
                w.state.objects[i].world_from_object.position_m = p;
            }
            let input = HumanInput {
                t: Duration::from_millis(u64::try_from(t_ms).unwrap()),
                twist: Twist { linear_m_per_s: s.linear, angular_rad_per_s: s.angular },
                gripper: if s.closed { Gripper::Closed } else { Gripper::Open },
            };
            let cmd = w.controller.tick(&input, &w.state);
            prop_assert!(cmd.twist.is_finite(), "{cmd:?}");
            prop_assert!((0.0..=1.0).contains(&cmd.alpha));
            prop_assert_eq!(cmd.gripper, input.gripper);
            let weights = w.controller.belief().weights();
            prop_assert!(weights.iter().all(|v| v.is_finite() && *v >= 0.0 && *v <= 0.95 + 1e-12), "{weights:?}");
            prop_assert!((weights.iter().sum::<f64>() - 1.0).abs() < 1e-9, "{weights:?}");
            if input.twist.is_finite() && cmd.fault.is_none() && cmd.assisted.is_none() {
                prop_assert_eq!(cmd.twist, input.twist, "no assistance means pure teleoperation");
            }
        }
    }
}
