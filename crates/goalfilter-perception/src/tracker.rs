//! From tags seen in a frame to where the scene's objects are: each tag is looked up in the
//! scene's marker map, an object's tags on its body are fused (all their corners refined at
//! once into the object's pose), a door's or drawer's own tag gives its joint's value relative
//! to the body, and an object not seen keeps its last pose with the time it was seen.
//!
//! Time and the arm's pose are arguments: the tracker reads no clock, and a wrist camera's
//! frame is placed by the end effector's pose at the frame's time, which the caller gives.

use std::time::Duration;

use goalfilter_core::{ObjectId, PerceivedState, Pose};
use goalfilter_sim::{JointKind, MarkerId, Scene};
use nalgebra::{Vector2, Vector3};

use crate::camera_file::Camera;
use crate::detect::Sighting;
use crate::pose::{Fit, refine, tag_corners_m, tag_pose};

/// How tags are trusted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerConfig {
    /// A tag's pose whose corners it explains worse than this (root mean square, pixels) is
    /// not used; nor is a fusion of several tags that disagree by more (then the best tag
    /// alone is). A detected tag's corners are found to well under a pixel, so a larger error
    /// means a wrong size or pose in the scene file, or a false detection.
    pub max_rms_error_px: f64,
}

impl Default for TrackerConfig {
    /// 2 pixels.
    fn default() -> Self {
        Self {
            max_rms_error_px: 2.0,
        }
    }
}

/// What is known of one object from the camera.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// The object.
    pub id: ObjectId,
    /// Where its body is, and when it was seen there (`None`: never seen).
    pub pose: Option<(Pose, Duration)>,
    /// Its joint's value (rad or m) from its moving part's tag, and when (`None`: never seen).
    pub joint: Option<(f64, Duration)>,
    /// The tags used the last time it was seen, body first.
    pub tags: Vec<MarkerId>,
    /// How well the last fit explained those tags' corners, pixels (root mean square).
    pub rms_error_px: f64,
}

impl Estimate {
    /// When anything of it was last seen.
    pub fn seen_at(&self) -> Option<Duration> {
        match (self.pose.map(|p| p.1), self.joint.map(|j| j.1)) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        }
    }
}

/// What one frame told.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrameReport {
    /// The scene's objects seen in it (indices into the scene's objects), in scene order.
    pub seen: Vec<usize>,
    /// Tags whose ids the scene does not have.
    pub unknown_tags: Vec<u16>,
    /// Tags of the scene whose fit was refused (too large an error, or no pose).
    pub refused_tags: Vec<MarkerId>,
}

/// Where each tag id is: its object's index and the marker's index on it.
type MarkerMap = Vec<Option<(usize, usize)>>;

/// The scene's objects as the camera sees them.
#[derive(Debug, Clone)]
pub struct Tracker {
    scene: Scene,
    camera: Camera,
    config: TrackerConfig,
    map: MarkerMap,
    estimates: Vec<Estimate>,
}

/// One tag of an object, fitted alone.
struct TagFit<'a> {
    sighting: &'a Sighting,
    marker: usize,
    fit: Fit,
}

impl Tracker {
    /// A tracker of `scene`'s objects by their markers, through `camera`.
    pub fn new(scene: Scene, camera: Camera, config: TrackerConfig) -> Self {
        let mut map: MarkerMap = vec![None; usize::from(MarkerId::COUNT)];
        for (i, o) in scene.objects.iter().enumerate() {
            for (k, m) in o.markers.iter().enumerate() {
                if let Some(slot) = map.get_mut(usize::from(m.id.0)) {
                    *slot = Some((i, k));
                }
            }
        }
        let estimates = scene
            .objects
            .iter()
            .map(|o| Estimate {
                id: o.id.clone(),
                pose: None,
                joint: None,
                tags: Vec::new(),
                rms_error_px: 0.0,
            })
            .collect();
        Self {
            scene,
            camera,
            config,
            map,
            estimates,
        }
    }

    /// The scene it tracks.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The camera it sees through.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// What is known of every object, in the scene's order.
    pub fn estimates(&self) -> &[Estimate] {
        &self.estimates
    }

    /// Takes one frame's tags, seen at `at` with the end effector at `world_from_ee` (used
    /// for a wrist camera only).
    pub fn update(
        &mut self,
        sightings: &[Sighting],
        at: Duration,
        world_from_ee: &Pose,
    ) -> FrameReport {
        let world_from_camera = self.camera.mount.world_from_camera(world_from_ee);
        let mut report = FrameReport::default();
        // Each known tag fitted alone, grouped by object.
        let mut by_object: Vec<Vec<TagFit<'_>>> =
            (0..self.scene.objects.len()).map(|_| Vec::new()).collect();
        for s in sightings {
            let Some(Some((i, k))) = self.map.get(usize::from(s.id)).copied() else {
                report.unknown_tags.push(s.id);
                continue;
            };
            let marker = &self.scene.objects[i].markers[k];
            match tag_pose(&self.camera.info, marker.size_m, &s.corners_px) {
                Some(fit) if fit.rms_error_px <= self.config.max_rms_error_px => {
                    by_object[i].push(TagFit {
                        sighting: s,
                        marker: k,
                        fit,
                    });
                }
                _ => report.refused_tags.push(marker.id),
            }
        }
        for (i, fits) in by_object.iter().enumerate() {
            if fits.is_empty() {
                continue;
            }
            self.take_object(i, fits, &world_from_camera, at);
            report.seen.push(i);
        }
        report
    }

    fn take_object(
        &mut self,
        i: usize,
        fits: &[TagFit<'_>],
        world_from_camera: &Pose,
        at: Duration,
    ) {
        let object = &self.scene.objects[i];
        let (body, moving): (Vec<&TagFit<'_>>, Vec<&TagFit<'_>>) =
            fits.iter().partition(|f| !object.markers[f.marker].moving);
        let mut tags = Vec::with_capacity(fits.len());
        let mut rms = 0.0;
        let mut camera_from_object = None;
        if let Some((fit, used)) = self.fuse(i, &body) {
            camera_from_object = Some(fit.camera_from_body);
            rms = fit.rms_error_px;
            tags.extend(used);
            let world_from_object = world_from_camera.compose(&fit.camera_from_body);
            self.estimates[i].pose = Some((world_from_object, at));
        }
        if let (Some(joint), false) = (object.joint.as_ref(), moving.is_empty()) {
            // The body as this frame saw it, else as last seen, else as the scene file has it.
            let camera_from_object = camera_from_object.unwrap_or_else(|| {
                let world_from_object = self.estimates[i]
                    .pose
                    .map_or(object.world_from_object, |p| p.0);
                world_from_camera.inverse().compose(&world_from_object)
            });
            let object_from_camera = camera_from_object.inverse();
            let mut sum = 0.0;
            for f in &moving {
                let marker = &object.markers[f.marker];
                let seen = object_from_camera.compose(&f.fit.camera_from_body);
                let zero = &marker.object_from_marker;
                let axis = joint.axis.into_inner();
                sum += match joint.kind {
                    JointKind::Revolute => {
                        let turn = seen.orientation * zero.orientation.inverse();
                        let q = turn.quaternion();
                        2.0 * q.imag().dot(&axis).atan2(q.w)
                    }
                    JointKind::Prismatic => (seen.position_m - zero.position_m).dot(&axis),
                };
                tags.push(marker.id);
                rms = f64::max(rms, f.fit.rms_error_px);
            }
            #[allow(clippy::cast_precision_loss)]
            let value = wrap(sum / moving.len() as f64, joint.kind);
            self.estimates[i].joint = Some((value.clamp(joint.lower, joint.upper), at));
        }
        self.estimates[i].tags = tags;
        self.estimates[i].rms_error_px = rms;
    }

    /// The body's pose from all its tags at once, and the tags used. Each tag's own pose is a
    /// start (so one tag's mirror-image ambiguity does not decide); the fit with the smallest
    /// error is kept, and if even it disagrees beyond the limit, the best single tag is.
    fn fuse(&self, i: usize, body: &[&TagFit<'_>]) -> Option<(Fit, Vec<MarkerId>)> {
        let object = &self.scene.objects[i];
        let best = body
            .iter()
            .min_by(|a, b| a.fit.rms_error_px.total_cmp(&b.fit.rms_error_px))?;
        let start_of = |f: &TagFit<'_>| {
            let marker = &object.markers[f.marker];
            f.fit
                .camera_from_body
                .compose(&marker.object_from_marker.inverse())
        };
        let single = Fit {
            camera_from_body: start_of(best),
            rms_error_px: best.fit.rms_error_px,
        };
        let best_id = object.markers[best.marker].id;
        if body.len() == 1 {
            return Some((single, vec![best_id]));
        }
        let mut points: Vec<Vector3<f64>> = Vec::with_capacity(4 * body.len());
        let mut seen: Vec<Vector2<f64>> = Vec::with_capacity(4 * body.len());
        for f in body {
            let marker = &object.markers[f.marker];
            for (c, px) in tag_corners_m(marker.size_m)
                .iter()
                .zip(&f.sighting.corners_px)
            {
                points.push(marker.object_from_marker.transform_point_m(c));
                seen.push(*px);
            }
        }
        let fused = body
            .iter()
            .filter_map(|f| refine(&self.camera.info, &points, &seen, start_of(f)))
            .min_by(|a, b| a.rms_error_px.total_cmp(&b.rms_error_px));
        match fused {
            Some(fit) if fit.rms_error_px <= self.config.max_rms_error_px => {
                let ids = body.iter().map(|f| object.markers[f.marker].id).collect();
                Some((fit, ids))
            }
            _ => Some((single, vec![best_id])),
        }
    }

    /// Writes every object into `out.objects` as last seen: the camera's pose and joint value
    /// where it has them, with when they were seen; otherwise the scene file's, seen at zero
    /// (as old as the session). The robot's part of `out` is left alone.
    pub fn perceive_into(&self, out: &mut PerceivedState) {
        out.objects.clear();
        for (o, e) in self.scene.objects.iter().zip(&self.estimates) {
            let pose = e.pose.map_or(o.world_from_object, |p| p.0);
            let joint = e.joint.map(|j| j.0);
            out.objects
                .push(o.perceived(pose, joint, e.seen_at().unwrap_or(Duration::ZERO)));
        }
    }
}

/// A hinge's angle into (−π, π]; a slide's value as it is.
fn wrap(value: f64, kind: JointKind) -> f64 {
    match kind {
        JointKind::Revolute => {
            let v = value.rem_euclid(std::f64::consts::TAU);
            if v > std::f64::consts::PI {
                v - std::f64::consts::TAU
            } else {
                v
            }
        }
        JointKind::Prismatic => value,
    }
}
