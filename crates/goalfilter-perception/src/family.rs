//! The AprilTag 36h11 family's codes as images: which of a tag's 10 × 10 cells are white, as
//! the reference library (`apriltag_to_image`) lays them out. The tag's size is the side of
//! its black square (the inner 8 × 8 cells); the outer ring of cells is a white margin.

use crate::error::{PerceptionError, Result};
use crate::image::GrayImage;

/// Cells across a whole 36h11 tag, margin included.
pub const TOTAL_CELLS: usize = 10;
/// Cells across its black square, whose side is the tag's size.
pub const BLACK_CELLS: usize = 8;

/// The 36h11 family's codes and bit layout.
#[derive(Debug, Clone)]
pub struct Family {
    codes: Vec<u64>,
    bit_x: Vec<u32>,
    bit_y: Vec<u32>,
}

impl Family {
    /// AprilTag 36h11 (587 codes).
    ///
    /// # Errors
    /// Only if the detector's library cannot create its table.
    #[allow(unsafe_code)]
    pub fn tag36h11() -> Result<Self> {
        // SAFETY: the constructor returns an owned family or null; a non-null family's `codes`
        // holds `ncodes` codes and `bit_x`/`bit_y` hold `nbits` cells each (the library's
        // `tag36h11.c` fills them from static tables). They are copied before the family is
        // destroyed, once.
        unsafe {
            let f = apriltag_sys::tag36h11_create();
            let Some(family) = f.as_ref() else {
                return Err(PerceptionError::Detector(
                    "could not create the 36h11 family".into(),
                ));
            };
            let copy = |p: *const u32, n: u32| {
                if p.is_null() {
                    Vec::new()
                } else {
                    std::slice::from_raw_parts(p, n as usize).to_vec()
                }
            };
            let codes = if family.codes.is_null() {
                Vec::new()
            } else {
                std::slice::from_raw_parts(family.codes, family.ncodes as usize).to_vec()
            };
            let out = Self {
                codes,
                bit_x: copy(family.bit_x, family.nbits),
                bit_y: copy(family.bit_y, family.nbits),
            };
            apriltag_sys::tag36h11_destroy(f);
            Ok(out)
        }
    }

    /// How many ids the family has.
    pub fn len(&self) -> usize {
        self.codes.len()
    }

    /// Whether it has none (never, for 36h11).
    pub fn is_empty(&self) -> bool {
        self.codes.is_empty()
    }

    /// Tag `id`'s cells, row by row from the top as printed: `true` is white. `None` for an id
    /// the family does not have.
    pub fn cells(&self, id: u16) -> Option<[[bool; TOTAL_CELLS]; TOTAL_CELLS]> {
        let code = *self.codes.get(usize::from(id))?;
        let mut cells = [[false; TOTAL_CELLS]; TOTAL_CELLS];
        // The white margin: the outer ring of cells.
        for (y, row) in cells.iter_mut().enumerate() {
            for (x, cell) in row.iter_mut().enumerate() {
                *cell = x == 0 || y == 0 || x == TOTAL_CELLS - 1 || y == TOTAL_CELLS - 1;
            }
        }
        let border = (TOTAL_CELLS - BLACK_CELLS) / 2;
        let nbits = self.bit_x.len();
        for i in 0..nbits {
            if code & (1 << (nbits - i - 1)) != 0 {
                let x = usize::try_from(*self.bit_x.get(i)?).ok()? + border;
                let y = usize::try_from(*self.bit_y.get(i)?).ok()? + border;
                cells[y][x] = true;
            }
        }
        Some(cells)
    }
}

impl Family {
    /// Tag `id` as a picture: its 10 × 10 cells, white margin included, `px_per_cell` pixels
    /// a side each (the black square is `8 × px_per_cell` across). `None` for an id the family
    /// does not have, or a picture larger than [`crate::image::MAX_SIDE_PX`].
    pub fn tag_image(&self, id: u16, px_per_cell: u32) -> Option<GrayImage> {
        let cells = self.cells(id)?;
        let side = u32::try_from(TOTAL_CELLS).ok()?.checked_mul(px_per_cell)?;
        if px_per_cell == 0 || side > crate::image::MAX_SIDE_PX {
            return None;
        }
        let mut image = GrayImage::new(side, side);
        let ppc = px_per_cell as usize;
        for (i, p) in image.pixels.iter_mut().enumerate() {
            let (x, y) = (i % (side as usize), i / (side as usize));
            if cells[y / ppc][x / ppc] {
                *p = 255;
            }
        }
        Some(image)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tags_have_a_white_margin_a_black_border_and_differ() {
        let f = Family::tag36h11().unwrap();
        assert_eq!(f.len(), 587);
        let a = f.cells(0).unwrap();
        let b = f.cells(1).unwrap();
        assert_ne!(a, b);
        let last = TOTAL_CELLS - 2;
        let black_ring = (1..=last).all(|i| !a[1][i] && !a[last][i] && !a[i][1] && !a[i][last]);
        assert!(black_ring);
        assert!(a[0].iter().all(|c| *c));
        assert!(f.cells(587).is_none());
        // Drawn: 3 px a cell, the margin white, the border black, the cells as the code says.
        let image = f.tag_image(0, 3).unwrap();
        assert_eq!((image.width_px, image.height_px), (30, 30));
        let at = |x: usize, y: usize| image.pixels[y * 30 + x];
        assert_eq!((at(1, 1), at(4, 4), at(29, 15)), (255, 0, 255));
        for (y, row) in a.iter().enumerate() {
            for (x, white) in row.iter().enumerate() {
                assert_eq!(at(3 * x + 1, 3 * y + 2) == 255, *white, "cell {x}, {y}");
            }
        }
        assert!(f.tag_image(587, 3).is_none() && f.tag_image(0, 0).is_none());
        assert!(f.tag_image(0, 900).is_none());
    }
}
