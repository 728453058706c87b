//! Camera images of tags at known poses, for the tests, the benchmark and the shipped example
//! images, and of a scene's markers where its objects are ([`scene_tags`]): each pixel's ray (through the lens's distortion) meets the nearest tag's plane or
//! else a textured background, four rays a pixel; then a lighting gradient, blur, sensor noise
//! and occluders, all seeded. Nothing here reads the detector: the truth is the poses given.

use goalfilter_core::{ObjectState, Pose};
use goalfilter_sim::Scene;
use nalgebra::{Vector2, Vector3};
use rand::{RngExt as _, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::camera::CameraInfo;
use crate::family::{BLACK_CELLS, Family, TOTAL_CELLS};
use crate::image::GrayImage;

/// A tag in the picture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacedTag {
    /// Its id in 36h11.
    pub id: u16,
    /// The side of its black square, metres.
    pub size_m: f64,
    /// Where it is: its frame (x right, y up, z out of the face) in the camera's optical frame.
    pub camera_from_tag: Pose,
}

/// What makes the picture hard.
#[derive(Debug, Clone, PartialEq)]
pub struct Effects {
    /// Gaussian sensor noise, standard deviation in grey levels.
    pub noise_sigma: f64,
    /// Blur: a box filter of this radius, pixels, applied twice (0 for none).
    pub blur_radius_px: usize,
    /// Lighting falls off by this fraction from the left edge to the right.
    pub gradient: f64,
    /// Rectangles painted over the picture, pixels: `[x, y, width, height]`.
    pub occluders: Vec<[u32; 4]>,
    /// The seed of the background's texture and the noise.
    pub seed: u64,
}

impl Default for Effects {
    fn default() -> Self {
        Self {
            noise_sigma: 0.0,
            blur_radius_px: 0,
            gradient: 0.0,
            occluders: Vec::new(),
            seed: 1,
        }
    }
}

/// Grey levels of a tag's white and black cells.
const WHITE: f64 = 235.0;
const BLACK: f64 = 20.0;

/// Renders pictures through one camera: each sample's ray (the lens's distortion undone) is
/// worked out once, for every picture after.
#[derive(Debug, Clone)]
pub struct Renderer {
    camera: CameraInfo,
    /// Four rays a pixel, row by row.
    rays: Vec<Vector3<f64>>,
    family: Option<Family>,
    /// The background's grey levels for one seed, kept by [`Renderer::keep_background`].
    background: Option<(u64, Vec<f64>)>,
}

/// Where in a pixel its four samples are.
const SAMPLES: [(f64, f64); 4] = [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)];

impl Renderer {
    /// A renderer for `camera`.
    pub fn new(camera: &CameraInfo) -> Self {
        let (w, h) = (camera.width_px as usize, camera.height_px as usize);
        let mut rays = Vec::with_capacity(w * h * SAMPLES.len());
        for v in 0..h {
            for u in 0..w {
                for (du, dv) in SAMPLES {
                    #[allow(clippy::cast_precision_loss)]
                    let n = camera.undistort(&Vector2::new(u as f64 + du, v as f64 + dv));
                    rays.push(Vector3::new(n.x, n.y, 1.0));
                }
            }
        }
        Self {
            camera: camera.clone(),
            rays,
            family: Family::tag36h11().ok(),
            background: None,
        }
    }

    /// Works out the background of `seed` once, so that pictures with that seed sample only
    /// the pixels near their tags: many pictures of one scene (a simulated camera) then take
    /// milliseconds each. The pictures are the same, bit for bit, as without it.
    pub fn keep_background(&mut self, seed: u64) {
        let texture = Texture::new(seed);
        let w = self.camera.width_px as usize;
        let level = (0..self.rays.len() / SAMPLES.len())
            .map(|i| {
                let (u, v) = (i % w, i / w);
                let mut sum = 0.0;
                for (du, dv) in SAMPLES {
                    #[allow(clippy::cast_precision_loss)]
                    let px = Vector2::new(u as f64 + du, v as f64 + dv);
                    sum += texture.at(&px);
                }
                sum / 4.0
            })
            .collect();
        self.background = Some((seed, level));
    }

    /// `tags` as the camera sees them, with `effects`.
    pub fn render(&self, tags: &[PlacedTag], effects: &Effects) -> GrayImage {
        let camera = &self.camera;
        let cells: Vec<Option<[[bool; TOTAL_CELLS]; TOTAL_CELLS]>> = tags
            .iter()
            .map(|t| self.family.as_ref().and_then(|f| f.cells(t.id)))
            .collect();
        let texture = Texture::new(effects.seed);
        let (w, h) = (camera.width_px as usize, camera.height_px as usize);
        let kept = self
            .background
            .as_ref()
            .filter(|(seed, level)| *seed == effects.seed && level.len() == w * h);
        // With the background kept, only pixels in some tag's box are sampled.
        let boxes: Option<Vec<[usize; 4]>> =
            kept.and_then(|_| tags.iter().map(|t| pixel_box(camera, t)).collect());
        let mut level = vec![0.0f64; w * h];
        for (i, out) in level.iter_mut().enumerate() {
            let (u, v) = (i % w, i / w);
            if let (Some((_, background)), Some(boxes)) = (kept, &boxes)
                && !boxes
                    .iter()
                    .any(|[x0, y0, x1, y1]| (*x0..=*x1).contains(&u) && (*y0..=*y1).contains(&v))
            {
                *out = background[i];
                continue;
            }
            let mut sum = 0.0;
            for (k, (du, dv)) in SAMPLES.iter().enumerate() {
                let ray = &self.rays[i * SAMPLES.len() + k];
                sum += shade(ray, tags, &cells).unwrap_or_else(|| {
                    #[allow(clippy::cast_precision_loss)]
                    texture.at(&Vector2::new(u as f64 + du, v as f64 + dv))
                });
            }
            *out = sum / 4.0;
        }
        finish(camera, level, effects)
    }
}

/// A camera's optical frame (x right, y down, z forward) at `eye_m` looking at `target_m`, in
/// the world (z up); `None` when it would look straight up or down (pick a target a little
/// off the vertical).
pub fn look_at(eye_m: &Vector3<f64>, target_m: &Vector3<f64>) -> Option<Pose> {
    let forward = (target_m - eye_m).try_normalize(1e-9)?;
    let right = forward.cross(&Vector3::z()).try_normalize(1e-6)?;
    let down = forward.cross(&right);
    let rotation = nalgebra::Rotation3::from_basis_unchecked(&[right, down, forward]);
    Some(Pose {
        position_m: *eye_m,
        orientation: nalgebra::UnitQuaternion::from_rotation_matrix(&rotation),
    })
}

/// The markers of `scene` placed as `objects` says its objects are (each object's pose and
/// joint value; objects are matched to the scene's by id), as a camera at `world_from_camera`
/// (its optical frame) would see them. Markers facing away from the camera are left out;
/// objects themselves are not drawn, so nothing hides a marker.
pub fn scene_tags(
    scene: &Scene,
    objects: &[ObjectState],
    world_from_camera: &Pose,
) -> Vec<PlacedTag> {
    let camera_from_world = world_from_camera.inverse();
    let mut tags = Vec::new();
    for o in objects {
        let Some(model) = scene.object(&o.id) else {
            continue;
        };
        for m in &model.markers {
            let object_from_marker = match (&model.joint, &o.joint, m.moving) {
                (Some(j), Some(state), true) => {
                    j.part_pose(state.value).compose(&m.object_from_marker)
                }
                _ => m.object_from_marker,
            };
            let camera_from_tag = camera_from_world
                .compose(&o.world_from_object)
                .compose(&object_from_marker);
            // The face's normal must point back at the camera.
            let normal = camera_from_tag.orientation * Vector3::z();
            if normal.dot(&camera_from_tag.position_m) >= 0.0 {
                continue;
            }
            tags.push(PlacedTag {
                id: m.id.0,
                size_m: m.size_m,
                camera_from_tag,
            });
        }
    }
    tags
}

/// Renders `tags` as `camera` sees them, with `effects` (one picture; [`Renderer`] for many).
pub fn render(camera: &CameraInfo, tags: &[PlacedTag], effects: &Effects) -> GrayImage {
    Renderer::new(camera).render(tags, effects)
}

/// Points along each side of a tag's outline (white margin included) that bound its picture.
const OUTLINE_POINTS_PER_SIDE: usize = 8;
/// Pixels added around a tag's box (the lens bends straight sides between the points).
const BOX_PAD_PX: f64 = 3.0;

/// The pixels a tag may cover, `[x0, y0, x1, y1]` inclusive, or `None` when that cannot be
/// bounded (a part of it behind the camera) and every pixel must be sampled.
fn pixel_box(camera: &CameraInfo, tag: &PlacedTag) -> Option<[usize; 4]> {
    #[allow(clippy::cast_precision_loss)]
    let half = tag.size_m * TOTAL_CELLS as f64 / BLACK_CELLS as f64 / 2.0;
    let corners = [(-half, -half), (half, -half), (half, half), (-half, half)];
    let (mut lo, mut hi) = (
        Vector2::repeat(f64::INFINITY),
        Vector2::repeat(f64::NEG_INFINITY),
    );
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        for j in 0..OUTLINE_POINTS_PER_SIDE {
            #[allow(clippy::cast_precision_loss)]
            let t = j as f64 / OUTLINE_POINTS_PER_SIDE as f64;
            let local = Vector3::new(a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t, 0.0);
            let px = camera.project(&tag.camera_from_tag.transform_point_m(&local))?;
            lo = lo.inf(&px);
            hi = hi.sup(&px);
        }
    }
    let (w, h) = (f64::from(camera.width_px), f64::from(camera.height_px));
    let clamp = |v: f64, max: f64| v.clamp(0.0, max - 1.0);
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    Some([
        clamp((lo.x - BOX_PAD_PX).floor(), w) as usize,
        clamp((lo.y - BOX_PAD_PX).floor(), h) as usize,
        clamp((hi.x + BOX_PAD_PX).ceil(), w) as usize,
        clamp((hi.y + BOX_PAD_PX).ceil(), h) as usize,
    ])
}

/// Blur, occluders, lighting and noise over the sampled grey levels.
fn finish(camera: &CameraInfo, mut level: Vec<f64>, effects: &Effects) -> GrayImage {
    let (w, h) = (camera.width_px as usize, camera.height_px as usize);
    for _ in 0..2 {
        box_blur(&mut level, w, h, effects.blur_radius_px);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(effects.seed ^ 0x9e37_79b9_7f4a_7c15);
    for r in &effects.occluders {
        let [x0, y0, rw, rh] = r.map(|v| v as usize);
        for y in y0..(y0 + rh).min(h) {
            for x in x0..(x0 + rw).min(w) {
                level[y * w + x] = 90.0 + 30.0 * ((x / 7 + y / 5) % 2) as f64;
            }
        }
    }
    let mut gray = GrayImage::new(camera.width_px, camera.height_px);
    for (i, value) in level.iter().enumerate() {
        #[allow(clippy::cast_precision_loss)]
        let x = (i % w) as f64 / w as f64;
        let lit = value * (1.0 - effects.gradient * x);
        let noisy = lit + effects.noise_sigma * gaussian(&mut rng);
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let byte = noisy.round().clamp(0.0, 255.0) as u8;
        gray.pixels[i] = byte;
    }
    gray
}

/// The grey level where `ray` (in the camera's frame) meets the nearest tag, if it meets one.
fn shade(
    ray: &Vector3<f64>,
    tags: &[PlacedTag],
    cells: &[Option<[[bool; TOTAL_CELLS]; TOTAL_CELLS]>],
) -> Option<f64> {
    let mut nearest: Option<(f64, f64)> = None;
    for (tag, grid) in tags.iter().zip(cells) {
        let Some(grid) = grid else { continue };
        let normal = tag.camera_from_tag.orientation * Vector3::z();
        let facing = normal.dot(ray);
        if facing.abs() < 1e-12 {
            continue;
        }
        let s = normal.dot(&tag.camera_from_tag.position_m) / facing;
        if s <= 0.0 || nearest.is_some_and(|(d, _)| d <= s) {
            continue;
        }
        let local = tag
            .camera_from_tag
            .orientation
            .inverse_transform_vector(&(ray * s - tag.camera_from_tag.position_m));
        #[allow(clippy::cast_precision_loss)]
        let cell_m = tag.size_m / BLACK_CELLS as f64;
        #[allow(clippy::cast_precision_loss)]
        let half = cell_m * TOTAL_CELLS as f64 / 2.0;
        let (col, row) = ((local.x + half) / cell_m, (half - local.y) / cell_m);
        #[allow(clippy::cast_precision_loss)]
        let inside =
            (0.0..TOTAL_CELLS as f64).contains(&col) && (0.0..TOTAL_CELLS as f64).contains(&row);
        if inside {
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let white = grid[row as usize][col as usize];
            nearest = Some((s, if white { WHITE } else { BLACK }));
        }
    }
    nearest.map(|(_, level)| level)
}

/// A cluttered table: blotches of grey at several scales, from the seed.
struct Texture {
    waves: Vec<(f64, f64, f64, f64)>,
}

impl Texture {
    fn new(seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let waves = (0..12)
            .map(|i| {
                let scale = 0.004 * f64::from(1 + i % 4) * f64::from(1 + i / 4);
                (
                    rng.random_range(-scale..scale),
                    rng.random_range(-scale..scale),
                    rng.random_range(0.0..std::f64::consts::TAU),
                    rng.random_range(8.0..22.0),
                )
            })
            .collect();
        Self { waves }
    }

    fn at(&self, px: &Vector2<f64>) -> f64 {
        let mut level = 128.0;
        for (a, b, phase, amplitude) in &self.waves {
            level += amplitude
                * (a * px.x * std::f64::consts::TAU + b * px.y * std::f64::consts::TAU + phase)
                    .sin();
        }
        level
    }
}

/// A box filter of `radius` along rows, then columns, in place.
fn box_blur(level: &mut [f64], w: usize, h: usize, radius: usize) {
    if radius == 0 {
        return;
    }
    let mut tmp = vec![0.0; level.len()];
    for y in 0..h {
        for x in 0..w {
            let (a, b) = (x.saturating_sub(radius), (x + radius).min(w - 1));
            let s: f64 = level[y * w + a..=y * w + b].iter().sum();
            #[allow(clippy::cast_precision_loss)]
            let mean = s / (b - a + 1) as f64;
            tmp[y * w + x] = mean;
        }
    }
    for x in 0..w {
        for y in 0..h {
            let (a, b) = (y.saturating_sub(radius), (y + radius).min(h - 1));
            let s: f64 = (a..=b).map(|yy| tmp[yy * w + x]).sum();
            #[allow(clippy::cast_precision_loss)]
            let mean = s / (b - a + 1) as f64;
            level[y * w + x] = mean;
        }
    }
}

/// A standard normal sample (Box–Muller).
fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}
