//! The primitive API a skill script sees, and running a script into a core [`Plan`].
//!
//! The API is documented once, in [`API_REFERENCE`]: the same text goes into the LLM skill
//! writer's prompt. Waypoints in an object's frame follow the object when it moves.

use std::cell::RefCell;
use std::rc::Rc;

use goalfilter_core::facts::{Affordances, JointKind};
use goalfilter_core::{Frame, Goal, Gripper, ObjectId, PerceivedState, Plan, Pose, Waypoint};
use mlua::{Lua, Table, Value};
use nalgebra::{Unit, UnitQuaternion, Vector3};

use crate::error::SkillError;
use crate::sandbox::{Budget, Sandbox};

/// The primitive API, as skill authors and LLM prompts read it.
pub const API_REFERENCE: &str = r#"Skill scripts are Luau. A script runs once, when the robot needs a plan for a goal; it builds
the plan by calling the functions below and does not move the robot itself. Positions are
metres, angles radians. Vectors are tables {x = ..., y = ..., z = ...}. A frame is an object id
(the waypoint then follows that object when it moves) or "world".

Queries
  goal() -> {action, object, target}      target is nil for one-object goals
  object(id) -> nil, or {id, position, yaw, size, graspable, container, surface, wiper,
                pourable, button, joint}
      position: the centre in the world; yaw: the heading about the vertical; size: extents
      joint (doors and drawers only): {type = "revolute" | "prismatic", axis, origin, handle,
      lower, upper, value}, all in the object's frame; handle is where the handle is now,
      value how far the joint is open now (radians or metres, lower = closed)
  objects() -> {id, ...}                  every object's id, in the scene's order
  ee() -> {position, gripper = "open" | "closed", held}
      held: the id of the object in the gripper, or nil

Plan building
  move_to(frame, x, y, z)           a waypoint at (x, y, z) in frame
  move_by(dx, dy, dz)               a waypoint offset from the last one, in its frame
  approach(id, offset)              a waypoint at offset (a vector) from object id's centre,
                                    in its frame
  orient(roll, pitch, yaw)          the end effector should be turned so at the last waypoint
                                    (in that waypoint's frame)
  within(hx, hy, hz)                any point within +-hx, +-hy, +-hz of the last waypoint (in
                                    its frame) will do, e.g. anywhere on a table: the robot
                                    aims at the one nearest the hand
  grasp() / release()               the gripper is expected closed / open at the last waypoint
                                    (the human presses the button; the plan waits for it)
  rotate_about(frame, axis, point, angle, steps)
                                    continue from the last waypoint (which must be in frame)
                                    along an arc of angle about the line through point
  slide_along(frame, axis, distance, steps)
                                    continue from the last waypoint (in frame) along a line

Helpers: vec(x, y, z), add(a, b), sub(a, b), scale(a, s), dot(a, b), cross(a, b), norm(a);
the math, string and table libraries. Give up with error("why") or assert(cond, "why") when
the scene is not as the skill needs (a failure, counted against the skill); call
decline("why") when the goal is not one this skill plans for (the robot then falls back to the
straight line toward the goal's object, and nothing is counted against the skill).
There is no file, network, clock, os, io, require or load."#;

/// The vector helpers, in Luau (defined before the sandbox is sealed, so scripts cannot change
/// them).
const PRELUDE: &str = r"
function vec(x, y, z) return {x = x, y = y, z = z} end
function add(a, b) return {x = a.x + b.x, y = a.y + b.y, z = a.z + b.z} end
function sub(a, b) return {x = a.x - b.x, y = a.y - b.y, z = a.z - b.z} end
function scale(a, s) return {x = a.x * s, y = a.y * s, z = a.z * s} end
function dot(a, b) return a.x * b.x + a.y * b.y + a.z * b.z end
function cross(a, b)
  return {x = a.y * b.z - a.z * b.y, y = a.z * b.x - a.x * b.z, z = a.x * b.y - a.y * b.x}
end
function norm(a) return math.sqrt(dot(a, a)) end
";

/// A joint as a skill sees it: the perceived joint, in the object's frame.
pub use goalfilter_core::JointState as SkillJoint;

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
    /// The object in the gripper, if any.
    pub held: Option<ObjectId>,
}

impl SkillScene {
    /// The scene as it was perceived: every object's pose, size, affordances and joint (the
    /// handle at the joint's current value), the end effector, the gripper and the object it
    /// holds.
    pub fn from_perceived(perceived: &PerceivedState) -> Self {
        Self {
            objects: perceived
                .objects
                .iter()
                .map(|o| SkillObject {
                    id: o.id.clone(),
                    world_from_object: o.world_from_object,
                    size_m: o.size_m,
                    affordances: o.affordances,
                    joint: o.joint,
                })
                .collect(),
            world_from_ee: perceived.robot.world_from_ee,
            gripper: perceived.robot.gripper,
            held: perceived.held.clone(),
        }
    }

    /// The object with this id.
    pub fn object(&self, id: &goalfilter_core::ObjectId) -> Option<&SkillObject> {
        self.objects.iter().find(|o| &o.id == id)
    }
}

#[derive(Debug, Default)]
struct RunState {
    scene: SkillScene,
    goal: Option<Goal>,
    waypoints: Vec<Waypoint>,
    /// Set by `decline(why)`: the script does not plan for this goal.
    declined: Option<String>,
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
        // `object(nil)` is nil, so `object(goal().target)` on a one-object goal reaches the
        // script's own check instead of failing in the argument conversion.
        lua.create_function(move |lua, id: Option<String>| {
            let st = s.borrow();
            let Some(id) = id else {
                return Ok(Value::Nil);
            };
            let id = ObjectId::new(id);
            match st.scene.objects.iter().find(|o| o.id == id) {
                Some(o) => Ok(Value::Table(object_table(lua, o)?)),
                None => Ok(Value::Nil),
            }
        })?,
    )?;
    let s = Rc::clone(state);
    g.set(
        "objects",
        lua.create_function(move |lua, ()| {
            let st = s.borrow();
            lua.create_sequence_from(st.scene.objects.iter().map(|o| o.id.as_str().to_owned()))
        })?,
    )?;
    let s = Rc::clone(state);
    g.set(
        "decline",
        lua.create_function(move |_, why: Option<String>| -> mlua::Result<()> {
            let why = why.unwrap_or_else(|| "no reason given".to_owned());
            s.borrow_mut().declined = Some(why.clone());
            Err(mlua::Error::runtime(format!("declined: {why}")))
        })?,
    )?;
    let s = Rc::clone(state);
    g.set(
        "ee",
        lua.create_function(move |lua, ()| {
            let st = s.borrow();
            let t = lua.create_table()?;
            t.set("held", st.scene.held.as_ref().map(ObjectId::as_str))?;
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

/// `move_to`, `move_by`, `approach`, `orient`, `grasp`, `release`, and the motions.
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
        "move_by",
        lua.create_function(move |_, (dx, dy, dz): (f64, f64, f64)| {
            let mut st = s.borrow_mut();
            let d = Vector3::new(dx, dy, dz);
            if !d.iter().all(|c| c.is_finite()) {
                return Err(mlua::Error::runtime("move_by: expected finite dx, dy, dz"));
            }
            let last = st
                .waypoints
                .last()
                .ok_or_else(|| mlua::Error::runtime("move_by: no waypoint yet to move from"))?;
            let next = waypoint(last.frame.clone(), last.position_m + d);
            st.waypoints.push(next);
            Ok(())
        })?,
    )?;
    let s = Rc::clone(state);
    g.set(
        "approach",
        lua.create_function(move |_, (id, offset): (String, Table)| {
            let mut st = s.borrow_mut();
            if id == "world" {
                return Err(mlua::Error::runtime("approach: expected an object id"));
            }
            let frame = frame_of(&id, &st)?;
            let offset = read_vector(&offset, "approach: offset")?;
            st.waypoints.push(waypoint(frame, offset));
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
    let s = Rc::clone(state);
    g.set(
        "within",
        lua.create_function(move |_, (hx, hy, hz): (f64, f64, f64)| {
            if ![hx, hy, hz].iter().all(|h| h.is_finite() && *h >= 0.0) {
                return Err(mlua::Error::runtime(
                    "within: expected finite half-extents, none negative",
                ));
            }
            let mut st = s.borrow_mut();
            let last = st
                .waypoints
                .last_mut()
                .ok_or_else(|| mlua::Error::runtime("within: no waypoint yet to widen"))?;
            last.extent_m = Vector3::new(hx, hy, hz);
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
    register_motions(lua, state)
}

/// `rotate_about`, `slide_along`: arcs and lines continuing from the last waypoint.
fn register_motions(lua: &Lua, state: &Rc<RefCell<RunState>>) -> mlua::Result<()> {
    let g = lua.globals();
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
            register_builders(lua, &state)?;
            lua.load(PRELUDE).set_name("prelude").exec()
        })?;
        Ok(Self { sandbox, state })
    }

    /// Runs the skill script `source` (named `name`) for `goal` against `scene` and returns the
    /// plan it built.
    ///
    /// # Errors
    /// The script's compile or run error, a budget it exceeded, [`SkillError::Declined`] when
    /// the script called `decline(why)`, or [`SkillError::Runtime`] when it built no (valid)
    /// plan.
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
            st.declined = None;
        }
        let ran = self.sandbox.run(name, source, |_, _| Ok(()));
        if let Some(reason) = self.state.borrow_mut().declined.take() {
            return Err(SkillError::Declined {
                name: name.to_owned(),
                reason,
            });
        }
        ran?;
        let waypoints = std::mem::take(&mut self.state.borrow_mut().waypoints);
        Plan::new(waypoints).map_err(|e| SkillError::Runtime {
            name: name.to_owned(),
            message: format!("the script built no usable plan: {e}"),
        })
    }
}
