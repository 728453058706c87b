//! Every task of every built-in scenario can be done in the simulator: a scripted operator with
//! a hand-written waypoint script per verb drives the end effector, and after each goal the
//! goal's predicate must hold.

use goalfilter_core::{Goal, Gripper, RobotCommand, Twist};
use goalfilter_sim::{
    BUILTINS, Held, JointKind, SimConfig, Truth, World, builtin_scenario, builtin_scene, evaluate,
};
use nalgebra::Vector3;

/// Steps allowed for one motion before the script gives up.
const MAX_STEPS: usize = 3_000;

struct Operator {
    world: World,
    gripper: Gripper,
}

impl Operator {
    fn step(&mut self, twist: Twist) {
        let command = RobotCommand {
            twist,
            gripper: self.gripper,
        };
        self.world.step(&command);
    }

    fn ee(&self) -> Vector3<f64> {
        self.world.world_from_ee().position_m
    }

    /// Straight to a point with a speed-limited P controller.
    fn go(&mut self, target: Vector3<f64>) {
        for _ in 0..MAX_STEPS {
            let error = target - self.ee();
            if error.norm() < 0.002 {
                return;
            }
            let v = error * 4.0;
            let v = if v.norm() > 0.2 {
                v * (0.2 / v.norm())
            } else {
                v
            };
            self.step(Twist::linear(v.x, v.y, v.z));
        }
        panic!("could not reach {target:?} from {:?}", self.ee());
    }

    /// Up to a safe height, across, and down.
    fn travel(&mut self, target: Vector3<f64>) {
        let high = 0.40;
        let here = self.ee();
        self.go(Vector3::new(here.x, here.y, high));
        self.go(Vector3::new(target.x, target.y, high));
        self.go(target);
    }

    fn set_gripper(&mut self, gripper: Gripper) {
        self.gripper = gripper;
        self.step(Twist::ZERO);
    }

    fn index(&self, id: &goalfilter_core::ObjectId) -> usize {
        self.world.scene().index_of(id).unwrap()
    }

    fn centre(&self, i: usize) -> Vector3<f64> {
        self.world.objects()[i].world_from_object.position_m
    }

    fn half(&self, i: usize) -> Vector3<f64> {
        self.world.scene().objects[i].half_size_m()
    }

    fn top(&self, i: usize) -> f64 {
        self.centre(i).z + self.half(i).z
    }

    fn held_index(&self) -> usize {
        match self.world.held() {
            Held::Object { index, .. } => index,
            other => panic!("expected to hold an object, hold {other:?}"),
        }
    }

    fn pick(&mut self, o: usize) {
        let c = self.centre(o);
        self.travel(Vector3::new(c.x, c.y, self.top(o) + 0.05));
        self.go(c);
        self.set_gripper(Gripper::Closed);
        self.go(c + Vector3::new(0.0, 0.0, 0.15));
    }

    /// Puts the held object on or in `t`; `spot` overrides where (for big surfaces).
    fn put(&mut self, t: usize, spot: Option<Vector3<f64>>) {
        let o = self.held_index();
        let half = self.half(o).z;
        let target = &self.world.scene().objects[t];
        let c = spot.unwrap_or_else(|| self.centre(t));
        let z = if target.affordances.container {
            self.centre(t).z - self.half(t).z + 0.01 + half + 0.005
        } else {
            self.top(t) + half + 0.005
        };
        self.travel(Vector3::new(c.x, c.y, z));
        self.set_gripper(Gripper::Open);
        let here = self.ee();
        self.go(here + Vector3::new(0.0, 0.0, 0.02));
        self.travel(self.world.scene().home.position_m);
    }

    /// Opens (`to_open`) or closes an articulated object through its handle.
    fn articulate(&mut self, o: usize, to_open: bool) {
        let handle = self.world.handle_position_m(o).unwrap();
        self.travel(handle);
        self.set_gripper(Gripper::Closed);
        assert_eq!(
            self.world.held(),
            Held::Handle { index: o },
            "did not catch the handle"
        );
        let joint = self.world.scene().objects[o].joint.clone().unwrap();
        let body = self.world.objects()[o].world_from_object;
        let axis = body.orientation * joint.axis.into_inner();
        for _ in 0..MAX_STEPS {
            let fraction = joint.fraction_open(self.world.objects()[o].joint_value);
            if (to_open && fraction >= 0.95) || (!to_open && fraction <= 0.0) {
                break;
            }
            let handle = self.world.handle_position_m(o).unwrap();
            let direction = match joint.kind {
                JointKind::Revolute => axis
                    .cross(&(handle - body.transform_point_m(&joint.origin_m)))
                    .normalize(),
                JointKind::Prismatic => axis,
            };
            let v = direction * if to_open { 0.1 } else { -0.1 };
            self.step(Twist::linear(v.x, v.y, v.z));
        }
        self.set_gripper(Gripper::Open);
        self.travel(self.world.scene().home.position_m);
    }

    fn pour(&mut self, t: usize) {
        let c = self.centre(t);
        self.travel(Vector3::new(c.x, c.y, self.top(t) + 0.15));
        let turn = |op: &mut Operator, rate: f64, steps: usize| {
            for _ in 0..steps {
                op.step(Twist {
                    linear_m_per_s: Vector3::zeros(),
                    angular_rad_per_s: Vector3::new(rate, 0.0, 0.0),
                });
            }
        };
        turn(self, 1.0, 157); // 1.57 rad at 1 rad/s
        turn(self, 0.0, 150); // hold 1.5 s
        turn(self, -1.0, 157);
    }

    fn wipe(&mut self, surface: usize) {
        let o = self.held_index();
        let c = self.centre(surface);
        let z = self.top(surface) + self.half(o).z + 0.005;
        self.travel(Vector3::new(c.x, c.y, z));
        for k in 0..8 {
            let dx = if k % 2 == 0 { 0.05 } else { -0.05 };
            self.go(Vector3::new(c.x + dx, c.y, z));
        }
    }

    fn push(&mut self, o: usize) {
        let c = self.centre(o);
        let start = Vector3::new(c.x - self.half(o).x - 0.06, c.y, c.z);
        self.travel(start);
        self.set_gripper(Gripper::Closed);
        assert_eq!(
            self.world.held(),
            Held::Nothing,
            "closing near the object grasped it"
        );
        self.go(start + Vector3::new(0.22, 0.0, 0.0));
        self.set_gripper(Gripper::Open);
        self.travel(self.world.scene().home.position_m);
    }

    fn press(&mut self, o: usize) {
        let c = self.centre(o);
        self.travel(Vector3::new(c.x, c.y, self.top(o) + 0.05));
        self.go(Vector3::new(c.x, c.y, self.top(o) - 0.015));
        self.go(Vector3::new(c.x, c.y, self.top(o) + 0.05));
    }

    fn achieve(&mut self, goal: &Goal) {
        let o = self.index(&goal.object);
        let t = goal.target.as_ref().map(|t| self.index(t));
        match goal.action.as_str() {
            "pick" => self.pick(o),
            "place" | "stack" => {
                let t = t.unwrap();
                // On a big surface, put the object back where it started.
                let big = self.world.scene().objects[t].size_m.x > 0.5;
                let spot = big.then(|| self.world.objects()[o].start_position_m);
                self.put(t, spot);
            }
            "open" => self.articulate(o, true),
            "close" => self.articulate(o, false),
            "pour" => self.pour(t.unwrap()),
            "wipe" => self.wipe(t.unwrap_or(o)),
            "push" => self.push(o),
            "press" => self.press(o),
            other => panic!("no script for {other}"),
        }
    }
}

#[test]
fn a_scripted_operator_achieves_every_task_of_every_builtin_scenario() {
    for b in BUILTINS {
        let scene = builtin_scene(b.name).unwrap();
        let scenario = builtin_scenario(b.name).unwrap();
        let mut op = Operator {
            world: World::new(scene, SimConfig::default()),
            gripper: Gripper::Open,
        };
        for task in &scenario.tasks {
            for goal in &task.goals {
                assert_ne!(
                    evaluate(&op.world, goal),
                    Truth::Holds,
                    "{}: {goal} held before its script",
                    b.name
                );
                op.achieve(goal);
                assert_eq!(
                    evaluate(&op.world, goal),
                    Truth::Holds,
                    "{}: task {:?}: {goal} does not hold",
                    b.name,
                    task.name
                );
            }
        }
    }
}
