//! The primitive API a skill script sees, and running a script into a core [`Plan`].
//!
//! Queries: `goal()` → `{action, object, target}`; `object(id)` → `{id, position, yaw, size,
//! graspable, container, surface, wiper, pourable, button, joint}` (positions in metres in the
//! world; a joint's `axis`, `origin` and `handle` in the object's frame, `handle` at the joint's
//! current `value`, with `lower`/`upper` limits, radians or metres), or nil; `ee()` →
//! `{position, gripper}`. Vectors are tables `{x=…, y=…, z=…}`.
//!
//! Plan building: `move_to(frame, x, y, z)` adds a waypoint in `frame` (an object id, or "world");
//! `orient(roll, pitch, yaw)` asks the end effector to be turned so (radians, in the last
//! waypoint's frame) at the last waypoint;
//! `grasp()` / `release()` mark the last waypoint as expecting the gripper closed / open (the
//! human still presses the button); `rotate_about(frame, axis, point, angle, steps)` and
//! `slide_along(frame, axis, distance, steps)` continue from the last waypoint (which must be in
//! `frame`) along an arc or a line. Waypoints in an object's frame follow the object when it moves.

use std::cell::RefCell;
use std::rc::Rc;

use goalfilter_core::facts::{Affordances, JointKind};
use goalfilter_core::{Frame, Goal, Gripper, ObjectId, Plan, Pose, Waypoint};
use mlua::{Lua, Table, Value};
use nalgebra::{Unit, UnitQuaternion, Vector3};

use crate::error::SkillError;
use crate::sandbox::{Budget, Sandbox};

/// A joint as a skill sees it, in its object's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SkillJoint {
    /// Hinge or slide.
    pub kind: JointKind,
    /// Axis (positive values open).
    pub axis: Vector3<f64>,
    /// A point on the hinge line, metres.
    pub origin_m: Vector3<f64>,
    /// Closed limit (rad or m).
    pub lower: f64,
    /// Open limit (rad or m).
    pub upper: f64,
    /// Current value (rad or m).
    pub value: f64,
    /// Where the handle is now, metres.
    pub handle_m: Vector3<f64>,
}

/// An object as a skill sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct SkillObject {
    /// Its id.
    pub id: ObjectId,
    /// Its pose in the world.
    pub world_from_object: Pose,
    /// Its extents, metres.
    pub size_m: Vector3<f64>,
    /// What can be done with it.
    pub affordances: Affordances,
    /// Its joint, if articulated.
    pub joint: Option<SkillJoint>,
}

/// The scene a skill runs against.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SkillScene {
    /// The objects.
    pub objects: Vec<SkillObject>,
    /// The end effector.
    pub world_from_ee: Pose,
    /// The gripper.
    pub gripper: Gripper,
}

#[derive(Debug, Default)]
struct RunState {
    scene: SkillScene,
    goal: Option<Goal>,
    waypoints: Vec<Waypoint>,
}

/// Runs skill scripts into plans.
#[derive(Debug)]
pub struct SkillRunner {
    sandbox: Sandbox,
    state: Rc<RefCell<RunState>>,
}

fn vector(lua: &Lua, v: &Vector3<f64>) -> mlua::Result<Table> {
    let t = lua.create_table()?;
    t.set("x", v.x)?;
    t.set("y", v.y)?;
    t.set("z", v.z)?;
    Ok(t)
}

fn read_vector(t: &Table, what: &str) -> mlua::Result<Vector3<f64>> {
    let v = Vector3::new(t.get::<f64>("x")?, t.get::<f64>("y")?, t.get::<f64>("z")?);
    if v.iter().all(|c| c.is_finite()) {
        Ok(v)
    } else {
        Err(mlua::Error::runtime(format!(
            "{what}: expected finite x, y, z"
        )))
    }
}

fn frame_of(name: &str, state: &RunState) -> mlua::Result<Frame> {
    if name == "world" {
        return Ok(Frame::World);
    }
    let id = ObjectId::new(name);
    if state.scene.objects.iter().any(|o| o.id == id) {
        Ok(Frame::Object(id))
    } else {
        Err(mlua::Error::runtime(format!(
            "no object {name:?} to use as a frame"
        )))
    }
}

/// Skill waypoints count as reached within 5 mm (tight enough that a door pushed to its closed
/// waypoint is closed).
const TOLERANCE_M: f64 = 0.005;

fn waypoint(frame: Frame, position_m: Vector3<f64>) -> Waypoint {
    Waypoint {
        frame,
        position_m,
        tolerance_m: TOLERANCE_M,
        ..Waypoint::world(0.0, 0.0, 0.0)
    }
}

fn object_table(lua: &Lua, o: &SkillObject) -> mlua::Result<Table> {
    let t = lua.create_table()?;
    t.set("id", o.id.as_str())?;
    t.set("position", vector(lua, &o.world_from_object.position_m)?)?;
    let heading = o.world_from_object.orientation * Vector3::x();
    t.set("yaw", heading.y.atan2(heading.x))?;
    t.set("size", vector(lua, &o.size_m)?)?;
    let a = o.affordances;
    for (name, on) in [
        ("graspable", a.graspable),
        ("container", a.container),
        ("surface", a.surface),
        ("wiper", a.wiper),
        ("pourable", a.pourable),
        ("button", a.button),
    ] {
        t.set(name, on)?;
    }
    if let Some(j) = &o.joint {
        let jt = lua.create_table()?;
        jt.set(
            "type",
            match j.kind {
                JointKind::Revolute => "revolute",
                JointKind::Prismatic => "prismatic",
            },
        )?;
        jt.set("axis", vector(lua, &j.axis)?)?;
        jt.set("origin", vector(lua, &j.origin_m)?)?;
        jt.set("handle", vector(lua, &j.handle_m)?)?;
        jt.set("lower", j.lower)?;
        jt.set("upper", j.upper)?;
        jt.set("value", j.value)?;
        t.set("joint", jt)?;
    }
    Ok(t)
}

/// `goal`, `object`, `ee`.
fn register_queries(lua: &Lua, state: &Rc<RefCell<RunState>>) -> mlua::Result<()> {
    let g = lua.globals();
    let s = Rc::clone(state);
    g.set(
        "goal",
        lua.create_function(move |lua, ()| {
            let st = s.borrow();
            let t = lua.create_table()?;
            if let Some(goal) = &st.goal {
                t.set("action", goal.action.as_str())?;
                t.set("object", goal.object.as_str())?;
                t.set("target", goal.target.as_ref().map(ObjectId::as_str))?;
            }
            Ok(t)
        })?,
    )?;
    let s = Rc::clone(state);
    g.set(
        "object",
        lua.create_function(move |lua, id: String| {
            let st = s.borrow();
            let id = ObjectId::new(id);
            match st.scene.objects.iter().find(|o| o.id == id) {
                Some(o) => Ok(Value::Table(object_table(lua, o)?)),
                None => Ok(Value::Nil),
            }
        })?,
    )?;
    let s = Rc::clone(state);
    g.set(
        "ee",
        lua.create_function(move |lua, ()| {
            let st = s.borrow();
            let t = lua.create_table()?;
            t.set("position", vector(lua, &st.scene.world_from_ee.position_m)?)?;
            t.set(
                "gripper",
                match st.scene.gripper {
                    Gripper::Open => "open",
                    Gripper::Closed => "closed",
                },
            )?;
            Ok(t)
        })?,
    )?;
    Ok(())
}

/// `move_to`, `orient`, `grasp`, `release`, `rotate_about`, `slide_along`.
fn register_builders(lua: &Lua, state: &Rc<RefCell<RunState>>) -> mlua::Result<()> {
    let g = lua.globals();
    let s = Rc::clone(state);
    g.set(
        "move_to",
        lua.create_function(move |_, (frame, x, y, z): (String, f64, f64, f64)| {
            let mut st = s.borrow_mut();
            let p = Vector3::new(x, y, z);
            if !p.iter().all(|c| c.is_finite()) {
                return Err(mlua::Error::runtime("move_to: expected finite x, y, z"));
            }
            let frame = frame_of(&frame, &st)?;
            st.waypoints.push(waypoint(frame, p));
            Ok(())
        })?,
    )?;
    let s = Rc::clone(state);
    g.set(
        "orient",
        lua.create_function(move |_, (roll, pitch, yaw): (f64, f64, f64)| {
            if ![roll, pitch, yaw].iter().all(|a| a.is_finite()) {
                return Err(mlua::Error::runtime("orient: expected finite angles"));
            }
            let mut st = s.borrow_mut();
            let last = st
                .waypoints
                .last_mut()
                .ok_or_else(|| mlua::Error::runtime("orient: no waypoint yet to turn"))?;
            last.orientation = Some(UnitQuaternion::from_euler_angles(roll, pitch, yaw));
            Ok(())
        })?,
    )?;
    for (name, gripper) in [("grasp", Gripper::Closed), ("release", Gripper::Open)] {
        let s = Rc::clone(state);
        g.set(
            name,
            lua.create_function(move |_, ()| {
                let mut st = s.borrow_mut();
                let last = st.waypoints.last_mut().ok_or_else(|| {
                    mlua::Error::runtime(format!("{name}: no waypoint yet to expect it at"))
                })?;
                last.gripper = Some(gripper);
                Ok(())
            })?,
        )?;
    }
    let s = Rc::clone(state);
    g.set(
        "rotate_about",
        lua.create_function(
            move |_, (frame, axis, point, angle, steps): (String, Table, Table, f64, u32)| {
                let mut st = s.borrow_mut();
                let frame = frame_of(&frame, &st)?;
                let axis = Unit::try_new(read_vector(&axis, "rotate_about: axis")?, 1e-9)
                    .ok_or_else(|| mlua::Error::runtime("rotate_about: the axis is zero"))?;
                let point = read_vector(&point, "rotate_about: point")?;
                let start = continue_from(&st, &frame, "rotate_about")?;
                if !angle.is_finite() || steps == 0 || steps > 1000 {
                    return Err(mlua::Error::runtime(
                        "rotate_about: expected a finite angle and 1..=1000 steps",
                    ));
                }
                for k in 1..=steps {
                    let turn = UnitQuaternion::from_axis_angle(
                        &axis,
                        angle * f64::from(k) / f64::from(steps),
                    );
                    st.waypoints
                        .push(waypoint(frame.clone(), point + turn * (start - point)));
                }
                Ok(())
            },
        )?,
    )?;
    let s = Rc::clone(state);
    g.set(
        "slide_along",
        lua.create_function(
            move |_, (frame, axis, distance, steps): (String, Table, f64, u32)| {
                let mut st = s.borrow_mut();
                let frame = frame_of(&frame, &st)?;
                let axis = Unit::try_new(read_vector(&axis, "slide_along: axis")?, 1e-9)
                    .ok_or_else(|| mlua::Error::runtime("slide_along: the axis is zero"))?;
                let start = continue_from(&st, &frame, "slide_along")?;
                if !distance.is_finite() || steps == 0 || steps > 1000 {
                    return Err(mlua::Error::runtime(
                        "slide_along: expected a finite distance and 1..=1000 steps",
                    ));
                }
                for k in 1..=steps {
                    let p =
                        start + axis.into_inner() * (distance * f64::from(k) / f64::from(steps));
                    st.waypoints.push(waypoint(frame.clone(), p));
                }
                Ok(())
            },
        )?,
    )?;
    Ok(())
}

/// The last waypoint's position, which must be in `frame`.
fn continue_from(st: &RunState, frame: &Frame, what: &str) -> mlua::Result<Vector3<f64>> {
    match st.waypoints.last() {
        Some(w) if &w.frame == frame => Ok(w.position_m),
        Some(_) => Err(mlua::Error::runtime(format!(
            "{what}: the last waypoint is in another frame"
        ))),
        None => Err(mlua::Error::runtime(format!(
            "{what}: no waypoint yet to start from"
        ))),
    }
}

impl SkillRunner {
    /// A runner with its own sandbox.
    ///
    /// # Errors
    /// [`SkillError::Setup`] if the sandbox cannot be made.
    pub fn new(budget: Budget) -> Result<Self, SkillError> {
        let state = Rc::new(RefCell::new(RunState::default()));
        let sandbox = Sandbox::with_api(budget, |lua| {
            register_queries(lua, &state)?;
            register_builders(lua, &state)
        })?;
        Ok(Self { sandbox, state })
    }

    /// Runs the skill script `source` (named `name`) for `goal` against `scene` and returns the
    /// plan it built.
    ///
    /// # Errors
    /// The script's compile or run error, a budget it exceeded, or [`SkillError::Runtime`] when it
    /// built no (valid) plan.
    pub fn plan(
        &self,
        name: &str,
        source: &str,
        goal: &Goal,
        scene: &SkillScene,
    ) -> Result<Plan, SkillError> {
        {
            let mut st = self.state.borrow_mut();
            st.scene = scene.clone();
            st.goal = Some(goal.clone());
            st.waypoints.clear();
        }
        self.sandbox.run(name, source, |_, _| Ok(()))?;
        let waypoints = std::mem::take(&mut self.state.borrow_mut().waypoints);
        Plan::new(waypoints).map_err(|e| SkillError::Runtime {
            name: name.to_owned(),
            message: format!("the script built no usable plan: {e}"),
        })
    }
}
