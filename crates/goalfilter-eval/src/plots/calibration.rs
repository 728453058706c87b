//! The reliability diagram: for each group, each inferring condition's MAP weight (mean per
//! tenth) against how often the MAP goal was right there; the diagonal is perfect calibration.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Drawn, Figure, distinct_colour, draw_legend, fail};
use crate::summary::GroupAnalysis;

/// Bins with fewer steps than this are left out of the lines (too few to say anything).
const MIN_STEPS: u64 = 20;

/// A condition's label and its (mean weight, share right) points.
type Line = (String, Vec<(f64, f64)>);

pub(super) struct Reliability {
    /// Per group: its name and a line per condition.
    pub panels: Vec<(String, Vec<Line>)>,
}

impl Reliability {
    pub(super) fn of(analysis: &[GroupAnalysis]) -> Self {
        let panels = analysis
            .iter()
            .map(|g| {
                let lines = g
                    .calibration
                    .iter()
                    .map(|c| {
                        let points = c
                            .table
                            .bins
                            .iter()
                            .filter(|b| b.steps >= MIN_STEPS)
                            .map(|b| {
                                let n = b.steps as f64;
                                (b.weight_sum / n, b.right as f64 / n)
                            })
                            .collect();
                        (
                            format!("{} (ECE {:.2})", c.condition, c.calibration_error),
                            points,
                        )
                    })
                    .collect();
                (g.group.name.clone(), lines)
            })
            .collect();
        Self { panels }
    }

    pub(super) fn is_empty(&self) -> bool {
        self.panels.iter().all(|(_, lines)| lines.is_empty())
    }
}

impl Figure for Reliability {
    fn size(&self) -> (u32, u32) {
        (
            u32::try_from(420 * self.panels.len().max(1)).unwrap_or(1680),
            460,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn {
        root.fill(&WHITE).map_err(fail)?;
        let root = root
            .titled(
                "calibration: the MAP weight against how often the MAP goal was right",
                ("sans-serif", 18),
            )
            .map_err(fail)?;
        for (area, (name, lines)) in root
            .split_evenly((1, self.panels.len().max(1)))
            .iter()
            .zip(&self.panels)
        {
            let (chart_area, legend) = area.split_vertically(330);
            let mut chart = ChartBuilder::on(&chart_area)
                .caption(name, ("sans-serif", 15))
                .margin(10)
                .x_label_area_size(36)
                .y_label_area_size(44)
                .build_cartesian_2d(0.0..1.0, 0.0..1.0)
                .map_err(fail)?;
            chart
                .configure_mesh()
                .x_desc("MAP weight")
                .y_desc("share right")
                .draw()
                .map_err(fail)?;
            chart
                .draw_series([PathElement::new(
                    vec![(0.0, 0.0), (1.0, 1.0)],
                    BLACK.mix(0.4).stroke_width(1),
                )])
                .map_err(fail)?;
            let mut entries = Vec::with_capacity(lines.len());
            for (k, (label, points)) in lines.iter().enumerate() {
                let colour = distinct_colour(k).unwrap_or_else(|| Palette99::pick(k).to_rgba());
                chart
                    .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))
                    .map_err(fail)?;
                chart
                    .draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))
                    .map_err(fail)?;
                entries.push((label.clone(), colour));
            }
            draw_legend(&legend, &entries)?;
        }
        Ok(())
    }
}
