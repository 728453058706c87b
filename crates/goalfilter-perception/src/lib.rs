//! goalfilter-perception: where objects are, from fiducial markers in camera images.
//!
//! **Main design decision:** detection is the reference AprilTag library's (C, 36h11, built
//! from the sources `apriltag-sys` ships and linked statically; the only `unsafe` of the crate
//! is in [`detect`] and [`family`]), and everything after it is ours and tested against poses we know: each tag's pose from its
//! corners through the camera's calibrated lens ([`pose`]: a homography, both of a planar
//! target's ambiguous poses refined by Gauss–Newton on the reprojection error, the better
//! kept), and the images the accuracy tests check are rendered by [`synth`] from known poses,
//! so no test depends on a photograph whose truth nobody knows.

pub mod camera;
pub mod camera_file;
pub mod detect;
pub mod device;
pub mod error;
pub mod family;
pub mod image;
pub mod pose;
pub mod raw_frame;
pub mod synth;
pub mod tracker;

pub use error::{PerceptionError, Result};
