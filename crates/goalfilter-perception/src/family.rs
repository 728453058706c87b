//! The AprilTag 36h11 family's codes as images: which of a tag's 10 × 10 cells are white, as
//! the reference library (`apriltag_to_image`) lays them out. The tag's size is the side of
//! its black square (the inner 8 × 8 cells); the outer ring of cells is a white margin.

use crate::error::{PerceptionError, Result};

/// Cells across a whole 36h11 tag, margin included.
pub const TOTAL_CELLS: usize = 10;
/// Cells across its black square, whose side is the tag's size.
pub const BLACK_CELLS: usize = 8;

/// The 36h11 family's codes and bit layout.
#[derive(Debug, Clone)]
pub struct Family {
    codes: Vec<usize>,
    bit_x: Vec<i8>,
    bit_y: Vec<i8>,
}

impl Family {
    /// AprilTag 36h11 (587 codes).
    ///
    /// # Errors
    /// Only if the detector's own table fails to build.
    pub fn tag36h11() -> Result<Self> {
        let f = kornia_apriltag::family::TagFamily::tag36_h11()
            .map_err(|e| PerceptionError::Detector(e.to_string()))?;
        Ok(Self {
            codes: f.code_data,
            bit_x: f.bit_x,
            bit_y: f.bit_y,
        })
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
                let x = usize::try_from(self.bit_x[i]).ok()? + border;
                let y = usize::try_from(self.bit_y[i]).ok()? + border;
                cells[y][x] = true;
            }
        }
        Some(cells)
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
    }
}
