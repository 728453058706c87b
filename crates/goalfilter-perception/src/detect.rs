//! AprilTag 36h11 detection on the reference C library (`apriltag-sys`, built from its own
//! sources and linked statically): the tags in a grey image, each with its id and its four
//! corners in pixels, in the order [`crate::pose::tag_corners_m`] gives them.
//!
//! The library is used as its authors configure it by default (quads found at half
//! resolution, edges refined at full resolution, up to 2 bits corrected, one thread), so its
//! figures are the ones its papers and users report. All `unsafe` in this crate is in this
//! file, and each block says why it is sound.

use std::ptr::NonNull;

use apriltag_sys as sys;
use nalgebra::Vector2;

use crate::error::{PerceptionError, Result};
use crate::image::GrayImage;

/// Bits the decoder may correct to reach an id (the reference library's default).
const MAX_CORRECTED_BITS: i32 = 2;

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

/// The C detector and the family it holds, created on first use.
struct Raw {
    detector: NonNull<sys::apriltag_detector_t>,
    family: NonNull<sys::apriltag_family_t>,
}

impl Raw {
    #[allow(unsafe_code)]
    fn new() -> Result<Self> {
        // SAFETY: both constructors take no arguments and return an owned object or null;
        // nulls are refused before anything is used, and each object is destroyed once, in
        // `Drop`, by its own destructor.
        unsafe {
            let family = NonNull::new(sys::tag36h11_create())
                .ok_or_else(|| derr("could not create the 36h11 family"))?;
            let Some(detector) = NonNull::new(sys::apriltag_detector_create()) else {
                sys::tag36h11_destroy(family.as_ptr());
                return Err(derr("could not create the detector"));
            };
            let raw = Self { detector, family };
            // One thread: the caller decides where detection runs.
            (*detector.as_ptr()).nthreads = 1;
            sys::apriltag_detector_add_family_bits(
                detector.as_ptr(),
                family.as_ptr(),
                MAX_CORRECTED_BITS,
            );
            Ok(raw)
        }
    }
}

impl Drop for Raw {
    #[allow(unsafe_code)]
    fn drop(&mut self) {
        // SAFETY: both pointers came from their constructors and are destroyed only here. The
        // detector is destroyed first, as the library's examples do, since it refers to the
        // family.
        unsafe {
            sys::apriltag_detector_destroy(self.detector.as_ptr());
            sys::tag36h11_destroy(self.family.as_ptr());
        }
    }
}

// SAFETY: `Raw` owns its detector and family outright; the library keeps no thread-local or
// global state for them, so moving them to another thread is sound. They are not `Sync`:
// detection mutates the detector.
#[allow(unsafe_code)]
unsafe impl Send for Raw {}

/// Finds tags, keeping the detector (and its decoding table) from one image to the next.
#[derive(Default)]
pub struct Detector {
    raw: Option<Raw>,
    /// A copy of the image the library may write into (it blurs in place at some settings).
    scratch: Vec<u8>,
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
    /// [`PerceptionError::Detector`] when the detector cannot be created.
    pub fn detect(&mut self, gray: &GrayImage) -> Result<Vec<Sighting>> {
        GrayImage::check_size("the image", gray.width_px, gray.height_px)?;
        let (width, height) = (gray.width_px as usize, gray.height_px as usize);
        if gray.pixels.len() != width * height {
            return Err(derr(format!(
                "the image holds {} pixels, not {width} × {height}",
                gray.pixels.len()
            )));
        }
        if self.raw.is_none() {
            self.raw = Some(Raw::new()?);
        }
        let Some(raw) = self.raw.as_ref() else {
            return Ok(Vec::new());
        };
        self.scratch.clear();
        self.scratch.extend_from_slice(&gray.pixels);
        let found = run(raw, &mut self.scratch, gray.width_px, gray.height_px)?;
        Ok(found)
    }
}

/// One detection through the library, its results copied out and freed.
#[allow(unsafe_code)]
fn run(raw: &Raw, pixels: &mut [u8], width_px: u32, height_px: u32) -> Result<Vec<Sighting>> {
    let width = i32::try_from(width_px).map_err(derr)?;
    let height = i32::try_from(height_px).map_err(derr)?;
    let mut image = sys::image_u8_t {
        width,
        height,
        stride: width,
        buf: pixels.as_mut_ptr(),
    };
    // SAFETY: `image` describes `pixels` exactly (its length was checked to be width ×
    // height, the stride is the width), and `pixels` outlives the call, which reads and may
    // write only inside it. The detector is valid (see `Raw`). The returned array and each
    // detection in it are the caller's, read while valid and freed once by
    // `apriltag_detections_destroy`.
    unsafe {
        let detections = sys::apriltag_detector_detect(raw.detector.as_ptr(), &raw mut image);
        let Some(detections) = NonNull::new(detections) else {
            return Err(derr("detection failed (no result from the library)"));
        };
        let array = detections.as_ref();
        let count = usize::try_from(array.size).unwrap_or(0);
        let mut out = Vec::with_capacity(count);
        for i in 0..count {
            // Read unaligned, so the byte pointer's alignment does not matter.
            #[allow(clippy::cast_ptr_alignment)]
            let slot = array
                .data
                .add(i * array.el_sz)
                .cast::<*mut sys::apriltag_detection_t>();
            let Some(det) = slot.read_unaligned().as_ref() else {
                continue;
            };
            let (Ok(id), Ok(hamming)) = (u16::try_from(det.id), u8::try_from(det.hamming)) else {
                continue;
            };
            // The library's corners go counter-clockwise from the tag's (-1, 1): bottom-left,
            // bottom-right, top-right, top-left as printed. `tests/accuracy.rs` holds them to
            // the truth.
            let p = |k: usize| Vector2::new(det.p[k][0], det.p[k][1]);
            out.push(Sighting {
                id,
                corners_px: [p(3), p(2), p(1), p(0)],
                decision_margin: det.decision_margin,
                hamming,
            });
        }
        sys::apriltag_detections_destroy(detections.as_ptr());
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn images_that_do_not_hold_their_size_are_refused_and_sizes_may_change() {
        let mut detector = Detector::new();
        let mut short = GrayImage::new(64, 48);
        short.pixels.pop();
        assert!(matches!(
            detector.detect(&short),
            Err(PerceptionError::Detector(m)) if m.contains("3071 pixels, not 64 × 48")
        ));
        assert!(matches!(
            detector.detect(&GrayImage::new(8, 48)),
            Err(PerceptionError::ImageSize { width: 8, .. })
        ));
        // One detector, images of several sizes, blank and noisy: nothing found, nothing
        // broken.
        for (w, h) in [(64, 48), (640, 480), (17, 333)] {
            let mut image = GrayImage::new(w, h);
            for (i, p) in image.pixels.iter_mut().enumerate() {
                *p = u8::try_from(i.wrapping_mul(2_654_435_761) >> 24 & 0xff).unwrap_or(0);
            }
            assert_eq!(detector.detect(&image).unwrap(), Vec::new(), "{w} × {h}");
        }
    }

    #[test]
    fn a_detector_may_move_to_another_thread() {
        let mut detector = Detector::new();
        detector.detect(&GrayImage::new(32, 32)).unwrap();
        let found = std::thread::spawn(move || detector.detect(&GrayImage::new(40, 40)))
            .join()
            .unwrap()
            .unwrap();
        assert!(found.is_empty());
    }
}
