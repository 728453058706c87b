//! Reading scene files: TOML → checked [`Scene`], with errors that name the file, the line, the
//! field and what was expected.
//!
//! Parsing rejects unknown fields and wrong types (serde with `deny_unknown_fields`, lines from
//! toml's spans); checking rejects non-finite numbers, empty or repeated ids, joints whose limits
//! are empty or whose value lies outside them, kinds and flags that contradict each other,
//! objects that overlap (on their axis-aligned bounds, by more than 1 cm, unless one holds the
//! other as a container), and objects outside the workspace or whose handle, top or centre the
//! hand cannot reach; markers are checked in `scene_markers`. Every problem of
//! meaning is reported, not just the first.

use nalgebra::{Unit, Vector3};
use serde::Deserialize;
use toml::Spanned;

use goalfilter_core::{ObjectId, Pose};

use crate::error::{Result, SimError};
use crate::scene::{
    Affordances, Joint, JointKind, MarkerId, ObjectKind, Scene, SceneObject, Shape, Workspace,
};
use crate::scene_markers::{MarkerFile, check_markers};

/// Penetration below which two objects count as touching, not overlapping.
const OVERLAP_TOLERANCE_M: f64 = 0.01;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    out_of_distribution: bool,
    robot: Spanned<RobotFile>,
    workspace: Spanned<WorkspaceFile>,
    objects: Vec<Spanned<ObjectFile>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotFile {
    home_m: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WorkspaceFile {
    min_m: [f64; 3],
    max_m: [f64; 3],
}

#[allow(clippy::struct_excessive_bools)] // The file's affordance flags.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectFile {
    id: String,
    label: String,
    #[serde(default)]
    aliases: Vec<String>,
    kind: ObjectKind,
    #[serde(default)]
    shape: Shape,
    position_m: [f64; 3],
    #[serde(default)]
    yaw_deg: f64,
    size_m: [f64; 3],
    #[serde(default)]
    graspable: bool,
    #[serde(default)]
    container: bool,
    #[serde(default)]
    surface: bool,
    #[serde(default)]
    wiper: bool,
    #[serde(default)]
    pourable: bool,
    #[serde(default)]
    button: bool,
    joint: Option<JointFile>,
    #[serde(default)]
    markers: Vec<Spanned<MarkerFile>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointFile {
    #[serde(rename = "type")]
    kind: JointKind,
    axis: [f64; 3],
    #[serde(default)]
    origin_m: [f64; 3],
    /// Degrees for hinges, metres for slides.
    limits: [f64; 2],
    /// Degrees for hinges, metres for slides; defaults to the lower limit (closed).
    value: Option<f64>,
    handle_m: [f64; 3],
}

/// 1-based line and column of a byte offset.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    (line, column)
}

/// Turns a toml/serde error into one that names the file and line.
pub(crate) fn parse_error(file: &str, text: &str, error: &toml::de::Error) -> SimError {
    let (line, column) = error
        .span()
        .map_or((1, 1), |span| line_column(text, span.start));
    SimError::Parse {
        file: file.to_owned(),
        line,
        column,
        message: error.message().trim().to_owned(),
    }
}

/// Builds [`SimError::Invalid`] errors for one file.
pub(crate) struct Checker<'a> {
    pub(crate) file: &'a str,
    pub(crate) text: &'a str,
}

impl Checker<'_> {
    /// An error about `field` (a dotted path) inside the table that starts at `span_start`: the
    /// line is that of the field's own key when the table spells it out, else the table's.
    pub(crate) fn invalid(
        &self,
        span_start: usize,
        field: impl Into<String>,
        problem: impl Into<String>,
    ) -> SimError {
        let field = field.into();
        let key = field.rsplit('.').next().unwrap_or(&field);
        let key = key.split(['[', ' ']).next().unwrap_or(key);
        let at = self.key_offset(span_start, key).unwrap_or(span_start);
        SimError::Invalid {
            file: self.file.to_owned(),
            line: line_column(self.text, at).0,
            field,
            problem: problem.into(),
        }
    }

    /// Where `key = …` is written in the table starting at `span_start` (up to the next array
    /// table header), if it is.
    fn key_offset(&self, span_start: usize, key: &str) -> Option<usize> {
        let rest = self.text.get(span_start..)?;
        let end = rest
            .get(1..)
            .and_then(|r| r.find("\n[["))
            .map_or(rest.len(), |i| i + 1);
        let mut offset = 0;
        for line in rest[..end].split_inclusive('\n') {
            let trimmed = line.trim_start();
            if let Some(after) = trimmed.strip_prefix(key)
                && after.trim_start().starts_with('=')
            {
                return Some(span_start + offset + (line.len() - trimmed.len()));
            }
            offset += line.len();
        }
        None
    }

    fn finite(&self, at: usize, field: &str, values: &[f64]) -> Result<()> {
        if values.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(self.invalid(at, field, format!("{values:?}: expected finite numbers")))
        }
    }
}

/// Parses and checks a scene file. `file` names it in errors (a path, or `builtin:NAME`).
///
/// Every problem of meaning in the file is reported, not only the first (a syntax or type
/// error stops the parser, so it comes alone).
///
/// # Errors
/// [`SimError::Parse`], or [`SimError::Invalid`] naming the file, line and field, or
/// [`SimError::Problems`] holding every such error when there are several.
pub fn parse_scene(file: &str, text: &str) -> Result<Scene> {
    let raw: SceneFile = toml::from_str(text).map_err(|e| parse_error(file, text, &e))?;
    let check = Checker { file, text };
    let mut problems = Vec::new();
    if raw.name.trim().is_empty() {
        problems.push(check.invalid(0, "name", "expected a non-empty name"));
    }
    let workspace_at = raw.workspace.span().start;
    let workspace = check_workspace(&check, workspace_at, &raw.workspace.into_inner())
        .map_err(|e| problems.push(e))
        .ok();
    let robot_at = raw.robot.span().start;
    let home_m = raw.robot.into_inner().home_m;
    match check.finite(robot_at, "robot.home_m", &home_m) {
        Err(e) => problems.push(e),
        Ok(()) if workspace.is_some_and(|w| !w.contains(&Vector3::from(home_m))) => {
            problems.push(check.invalid(
                robot_at,
                "robot.home_m",
                format!("{home_m:?} lies outside the workspace"),
            ));
        }
        Ok(()) => {}
    }
    let mut objects: Vec<(usize, SceneObject)> = Vec::with_capacity(raw.objects.len());
    let mut markers = Vec::new();
    for (i, spanned) in raw.objects.into_iter().enumerate() {
        let at = spanned.span().start;
        let object = check_object(
            &check,
            (at, i),
            spanned.into_inner(),
            &mut markers,
            &mut problems,
        );
        let Some(object) = object else {
            continue;
        };
        if objects.iter().any(|(_, o)| o.id == object.id) {
            problems.push(check.invalid(
                at,
                format!("objects[{i}].id"),
                format!("{:?} is used twice", object.id.as_str()),
            ));
            continue;
        }
        if let Some(w) = &workspace {
            check_reach(&check, at, i, &object, w, &mut problems);
        }
        objects.push((at, object));
    }
    check_overlaps(&check, &objects, &mut problems);
    match (problems.len(), workspace) {
        (0, Some(workspace)) => Ok(Scene {
            name: raw.name,
            description: raw.description,
            out_of_distribution: raw.out_of_distribution,
            home: Pose::from_position_m(home_m[0], home_m[1], home_m[2]),
            workspace,
            objects: objects.into_iter().map(|(_, o)| o).collect(),
        }),
        (1, _) => Err(problems.remove(0)),
        _ => {
            // In the file's order: by line.
            problems.sort_by_key(|p| match p {
                SimError::Invalid { line, .. } => *line,
                _ => 0,
            });
            Err(SimError::Problems {
                file: file.to_owned(),
                problems,
            })
        }
    }
}

fn check_workspace(check: &Checker<'_>, at: usize, ws: &WorkspaceFile) -> Result<Workspace> {
    check.finite(at, "workspace.min_m", &ws.min_m)?;
    check.finite(at, "workspace.max_m", &ws.max_m)?;
    if (0..3).any(|i| ws.min_m[i] >= ws.max_m[i]) {
        return Err(check.invalid(
            at,
            "workspace",
            format!(
                "min_m {:?} must be below max_m {:?} on every axis",
                ws.min_m, ws.max_m
            ),
        ));
    }
    Ok(Workspace {
        min_m: Vector3::from(ws.min_m),
        max_m: Vector3::from(ws.max_m),
    })
}

/// How far outside the workspace a point the hand must reach may lie (a table top flush with
/// the workspace floor is reachable).
const REACH_TOLERANCE_M: f64 = 0.01;

/// The hand moves only inside the workspace box (the safety layer clips every command to it),
/// so an object is usable only if its centre lies above the box's floor plan and the point the
/// hand must reach — a door's or drawer's handle, a button's or a fixture's top, any other
/// object's centre — lies inside the box.
fn check_reach(
    check: &Checker<'_>,
    at: usize,
    i: usize,
    o: &SceneObject,
    w: &Workspace,
    problems: &mut Vec<SimError>,
) {
    let field = format!("objects[{i}] ({}).position_m", o.id);
    let c = o.world_from_object.position_m;
    let inside = |p: &Vector3<f64>, axes: std::ops::Range<usize>| {
        axes.into_iter().all(|k| {
            p[k] >= w.min_m[k] - REACH_TOLERANCE_M && p[k] <= w.max_m[k] + REACH_TOLERANCE_M
        })
    };
    let bounds = format!("{:?} to {:?}", w.min_m.as_slice(), w.max_m.as_slice());
    if !inside(&c, 0..2) {
        problems.push(check.invalid(
            at,
            field,
            format!(
                "[{:.3}, {:.3}, {:.3}] lies outside the workspace ({bounds})",
                c.x, c.y, c.z
            ),
        ));
        return;
    }
    let (what, reach) = match &o.joint {
        Some(j) => (
            "its handle",
            o.world_from_object
                .transform_point_m(&j.handle_at(j.initial)),
        ),
        None if o.affordances.button || o.kind == ObjectKind::Fixture => {
            ("its top", c + Vector3::new(0.0, 0.0, o.half_size_m().z))
        }
        None => ("its centre", c),
    };
    if !inside(&reach, 0..3) {
        problems.push(check.invalid(
            at,
            field,
            format!(
                "unreachable by the arm: {what} at [{:.3}, {:.3}, {:.3}] lies outside the \
                 workspace the hand moves in ({bounds})",
                reach.x, reach.y, reach.z
            ),
        ));
    }
}

fn check_object(
    check: &Checker<'_>,
    (at, i): (usize, usize),
    o: ObjectFile,
    markers_seen: &mut Vec<(MarkerId, String)>,
    problems: &mut Vec<SimError>,
) -> Option<SceneObject> {
    let before = problems.len();
    let name = format!("objects[{i}] ({})", o.id);
    let field = |f: &str| format!("{name}.{f}");
    let id_ok = !o.id.is_empty()
        && o.id
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if !id_ok {
        problems.push(check.invalid(
            at,
            format!("objects[{i}].id"),
            format!("{:?}: expected letters, digits, '_', '-' or '.'", o.id),
        ));
    }
    if o.label.trim().is_empty() {
        problems.push(check.invalid(at, field("label"), "expected a non-empty label"));
    }
    for (f, values) in [
        ("position_m", &o.position_m[..]),
        ("yaw_deg", &[o.yaw_deg][..]),
        ("size_m", &o.size_m[..]),
    ] {
        if let Err(e) = check.finite(at, &field(f), values) {
            problems.push(e);
        }
    }
    if o.size_m.iter().any(|&v| v <= 0.0) {
        problems.push(check.invalid(
            at,
            field("size_m"),
            format!("{:?}: expected positive extents", o.size_m),
        ));
    }
    let contradiction = match o.kind {
        _ if o.graspable && o.kind != ObjectKind::Rigid => {
            Some("graspable objects must be of kind \"rigid\"")
        }
        _ if (o.wiper || o.pourable) && !o.graspable => {
            Some("wiper and pourable objects must be graspable")
        }
        _ if o.button && o.kind != ObjectKind::Fixture => {
            Some("buttons must be of kind \"fixture\"")
        }
        ObjectKind::Articulated if o.joint.is_none() => {
            Some("articulated objects need a [objects.joint] table")
        }
        ObjectKind::Rigid | ObjectKind::Fixture if o.joint.is_some() => {
            Some("only articulated objects have a joint")
        }
        _ => None,
    };
    if let Some(problem) = contradiction {
        problems.push(check.invalid(at, field("kind"), problem));
    }
    let has_joint = o.joint.is_some();
    let joint = match o.joint.map(|j| check_joint(check, at, &field("joint"), &j)) {
        Some(Err(e)) => {
            problems.push(e);
            None
        }
        Some(Ok(j)) => Some(j),
        None => None,
    };
    let markers = check_markers(
        check,
        (i, &o.id),
        has_joint,
        o.markers,
        markers_seen,
        problems,
    );
    if problems.len() > before {
        return None;
    }
    Some(SceneObject {
        id: ObjectId::new(&o.id),
        label: o.label.trim().to_owned(),
        aliases: o.aliases,
        kind: o.kind,
        shape: o.shape,
        world_from_object: Pose::from_position_yaw(
            Vector3::from(o.position_m),
            o.yaw_deg.to_radians(),
        ),
        size_m: Vector3::from(o.size_m),
        affordances: Affordances {
            graspable: o.graspable,
            container: o.container,
            surface: o.surface,
            wiper: o.wiper,
            pourable: o.pourable,
            button: o.button,
        },
        joint,
        markers,
    })
}

fn check_joint(check: &Checker<'_>, at: usize, name: &str, j: &JointFile) -> Result<Joint> {
    let field = |f: &str| format!("{name}.{f}");
    check.finite(at, &field("axis"), &j.axis)?;
    check.finite(at, &field("origin_m"), &j.origin_m)?;
    check.finite(at, &field("handle_m"), &j.handle_m)?;
    check.finite(at, &field("limits"), &j.limits)?;
    let axis = Unit::try_new(Vector3::from(j.axis), 1e-9)
        .ok_or_else(|| check.invalid(at, field("axis"), "expected a non-zero direction"))?;
    let [lower, upper] = j.limits;
    if lower >= upper {
        return Err(check.invalid(
            at,
            field("limits"),
            format!("{:?}: expected [closed, open] with closed < open", j.limits),
        ));
    }
    let value = j.value.unwrap_or(lower);
    if !(lower..=upper).contains(&value) {
        return Err(check.invalid(
            at,
            field("value"),
            format!("{value} lies outside the limits {:?}", j.limits),
        ));
    }
    let to_internal = |v: f64| match j.kind {
        JointKind::Revolute => v.to_radians(),
        JointKind::Prismatic => v,
    };
    Ok(Joint {
        kind: j.kind,
        axis,
        origin_m: Vector3::from(j.origin_m),
        lower: to_internal(lower),
        upper: to_internal(upper),
        initial: to_internal(value),
        handle_m: Vector3::from(j.handle_m),
    })
}

/// Axis-aligned bounds of an object at its scene pose.
fn bounds(o: &SceneObject) -> (Vector3<f64>, Vector3<f64>) {
    let r = o.footprint_radius_m();
    let half = o.half_size_m();
    let c = o.world_from_object.position_m;
    // The footprint's bounding square under any yaw is within ±r; for unrotated boxes use the
    // exact extents.
    let yaw_free = o.world_from_object.orientation.angle() < 1e-9;
    let (hx, hy) = if yaw_free && o.shape == Shape::Box {
        (half.x, half.y)
    } else {
        (r, r)
    };
    let h = Vector3::new(hx, hy, half.z);
    (c - h, c + h)
}

fn check_overlaps(
    check: &Checker<'_>,
    objects: &[(usize, SceneObject)],
    problems: &mut Vec<SimError>,
) {
    for (j, (at, b)) in objects.iter().enumerate() {
        for (_, a) in &objects[..j] {
            let holds = |outer: &SceneObject, inner: &SceneObject| {
                outer.affordances.container && {
                    let (lo, hi) = bounds(outer);
                    let c = inner.world_from_object.position_m;
                    (0..3).all(|k| c[k] >= lo[k] && c[k] <= hi[k])
                }
            };
            if holds(a, b) || holds(b, a) {
                continue;
            }
            let (alo, ahi) = bounds(a);
            let (blo, bhi) = bounds(b);
            let depth = (0..3)
                .map(|k| ahi[k].min(bhi[k]) - alo[k].max(blo[k]))
                .fold(f64::INFINITY, f64::min);
            if depth > OVERLAP_TOLERANCE_M {
                problems.push(check.invalid(
                    *at,
                    format!("objects[{j}] ({}).position_m", b.id),
                    format!(
                        "overlaps {} by {:.3} m; expected objects to touch at most",
                        a.id, depth
                    ),
                ));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_columns_are_one_based() {
        let text = "a = 1\nbb = 2\n";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 6), (2, 1));
        assert_eq!(line_column(text, 9), (2, 4));
    }
}
