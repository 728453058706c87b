//! The sweep's plot: per analysis group, each condition's control-time saving against
//! teleop's over the swept parameter's values; the zero line is teleop.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Drawn, Figure, distinct_colour, draw_legend, fail};
use crate::sweep::SweepPoint;

/// A condition's label and its (value, saving in %) points.
type Line = (String, Vec<(f64, f64)>);

pub(super) struct Sweep {
    pub param: String,
    /// Per group: its name and a line per condition.
    pub panels: Vec<(String, Vec<Line>)>,
}

impl Sweep {
    pub(super) fn of(param: &str, points: &[SweepPoint]) -> Self {
        let mut panels: Vec<(String, Vec<Line>)> = Vec::new();
        for p in points.iter().filter(|p| p.condition != "teleop") {
            let Some(saving) = p.control_saving else {
                continue;
            };
            let k = panels
                .iter()
                .position(|(g, _)| *g == p.group)
                .unwrap_or_else(|| {
                    panels.push((p.group.clone(), Vec::new()));
                    panels.len() - 1
                });
            let lines = &mut panels[k].1;
            let line = lines
                .iter()
                .position(|(c, _)| *c == p.condition)
                .unwrap_or_else(|| {
                    lines.push((p.condition.clone(), Vec::new()));
                    lines.len() - 1
                });
            lines[line].1.push((p.value, 100.0 * saving));
        }
        Self {
            param: param.to_owned(),
            panels,
        }
    }
}

impl Figure for Sweep {
    fn size(&self) -> (u32, u32) {
        (
            150 + 430 * u32::try_from(self.panels.len().max(1)).unwrap_or(1),
            420,
        )
    }

    fn draw<DB: DrawingBackend>(&self, outer: &DrawingArea<DB, Shift>) -> Drawn {
        outer.fill(&WHITE).map_err(fail)?;
        let (root, legend) = outer.split_horizontally(self.size().0 - 150);
        let areas = root.split_evenly((1, self.panels.len().max(1)));
        let all = self
            .panels
            .iter()
            .flat_map(|(_, l)| l.iter().flat_map(|(_, p)| p));
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, -10.0_f64, 10.0_f64);
        for &(x, y) in all {
            (x0, x1) = (x0.min(x), x1.max(x));
            (y0, y1) = (y0.min(y), y1.max(y));
        }
        if x0 >= x1 {
            (x0, x1) = (x0.min(0.0), x0.max(0.0) + 1.0);
        }
        let pad = 0.05 * (x1 - x0);
        let mut entries: Vec<(String, RGBAColor)> = Vec::new();
        for ((group, lines), area) in self.panels.iter().zip(&areas) {
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("{group}: control time saved vs teleop"),
                    ("sans-serif", 16),
                )
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .build_cartesian_2d(x0 - pad..x1 + pad, y0 - 5.0..y1 + 5.0)
                .map_err(fail)?;
            chart
                .configure_mesh()
                .x_desc(self.param.as_str())
                .y_desc("saving (%)")
                .draw()
                .map_err(fail)?;
            chart
                .draw_series(LineSeries::new(
                    vec![(x0 - pad, 0.0), (x1 + pad, 0.0)],
                    BLACK.stroke_width(1),
                ))
                .map_err(fail)?;
            for (name, points) in lines {
                let k = entries
                    .iter()
                    .position(|(n, _)| n == name)
                    .unwrap_or_else(|| {
                        let k = entries.len();
                        let color =
                            distinct_colour(k).unwrap_or_else(|| Palette99::pick(k).to_rgba());
                        entries.push((name.clone(), color));
                        k
                    });
                let color = entries[k].1;
                chart
                    .draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))
                    .map_err(fail)?;
                chart
                    .draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled())))
                    .map_err(fail)?;
            }
        }
        draw_legend(&legend, &entries)
    }
}
