//! AprilTag 36h11 detection on `kornia-apriltag` (pure Rust): the tags in a grey image, each
//! with its id and its four corners in pixels, in the order [`crate::pose::tag_corners_m`]
//! gives them. The decoder's buffers are kept for the next image of the same size.

use kornia_apriltag::family::TagFamilyKind;
use kornia_apriltag::{AprilTagDecoder, DecodeTagsConfig};
use kornia_image::{Image, ImageSize};
use nalgebra::Vector2;

use crate::error::{PerceptionError, Result};
use crate::image::GrayImage;

/// A tag seen in an image.
#[derive(Debug, Clone, PartialEq)]
pub struct Sighting {
    /// Its id.
    pub id: u16,
    /// Its black square's corners, pixels: top-left, top-right, bottom-right, bottom-left as
    /// printed.
    pub corners_px: [Vector2<f64>; 4],
    /// How far the decoded bits were from the nearest ambiguity (the detector's confidence).
    pub decision_margin: f32,
    /// Bits corrected to reach the id.
    pub hamming: u8,
}

/// Finds tags, reusing its buffers from one image to the next.
#[derive(Default)]
pub struct Detector {
    decoder: Option<(ImageSize, AprilTagDecoder)>,
}

impl std::fmt::Debug for Detector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Detector").finish_non_exhaustive()
    }
}

fn derr(e: impl std::fmt::Display) -> PerceptionError {
    PerceptionError::Detector(e.to_string())
}

impl Detector {
    /// A detector of 36h11 tags.
    pub fn new() -> Self {
        Self::default()
    }

    /// The tags in `gray`.
    ///
    /// # Errors
    /// [`PerceptionError::ImageSize`] for an image too small or too large,
    /// [`PerceptionError::Detector`] when the detector fails.
    pub fn detect(&mut self, gray: &GrayImage) -> Result<Vec<Sighting>> {
        GrayImage::check_size("the image", gray.width_px, gray.height_px)?;
        let size = ImageSize {
            width: gray.width_px as usize,
            height: gray.height_px as usize,
        };
        if self.decoder.as_ref().is_none_or(|(s, _)| *s != size) {
            let config = DecodeTagsConfig::new(vec![TagFamilyKind::Tag36H11]).map_err(derr)?;
            self.decoder = Some((size, AprilTagDecoder::new(config, size).map_err(derr)?));
        }
        let Some((_, decoder)) = self.decoder.as_mut() else {
            return Ok(Vec::new());
        };
        let image = Image::<u8, 1>::new(size, gray.pixels.clone()).map_err(derr)?;
        let found = decoder.decode(&image).map_err(derr)?;
        decoder.clear();
        Ok(found
            .into_iter()
            .map(|d| {
                // The quad's corners are in the image's order, whichever way up the tag is;
                // its homography is turned to the decoded code, so the tag's own corners come
                // from it (as the reference library's `det->p` do). `tests/accuracy.rs` holds
                // them to the truth.
                let px = |x: f32, y: f32| {
                    let p = d.quad.homography_project(x, y);
                    Vector2::new(f64::from(p.x), f64::from(p.y))
                };
                Sighting {
                    id: d.id,
                    corners_px: [px(-1.0, -1.0), px(1.0, -1.0), px(1.0, 1.0), px(-1.0, 1.0)],
                    decision_margin: d.decision_margin,
                    hamming: d.hamming,
                }
            })
            .collect())
    }
}
