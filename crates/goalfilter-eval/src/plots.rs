//! The plots, each drawn once as SVG and once as PNG (`plotters`; text in the `DejaVu Sans` font, which
//! ships in `assets/` with its licence, so no system font is needed): bars with error bars per
//! analysis group for time (control time shaded inside total time), success, goal accuracy and
//! assist/inference; the learning curve out of distribution; one trial's belief over time.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::coord::ranged1d::SegmentValue;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::error::{EvalError, Result};
use crate::summary::{GroupAnalysis, SummaryRow};
use crate::trial::BeliefSample;

mod calibration;
mod sweep;

/// The font figures are drawn in (`DejaVuSans.ttf`), for the project's other drawings too.
pub static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

type Drawn = std::result::Result<(), String>;

fn fail<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// A figure that can draw itself on any backend.
trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn;
}

/// Draws `figure` into `dir/NAME.svg` and `dir/NAME.png`.
fn render(dir: &Path, name: &str, figure: &impl Figure) -> Result<()> {
    REGISTER.call_once(|| {
        // The font is ours and valid; if it were not, text would fail below with a message.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
    let svg = dir.join(format!("{name}.svg"));
    let png = dir.join(format!("{name}.png"));
    let error = |path: &Path| {
        let path = path.to_owned();
        move |problem| EvalError::Plot { path, problem }
    };
    {
        let root = SVGBackend::new(&svg, figure.size()).into_drawing_area();
        figure.draw(&root).map_err(error(&svg))?;
        root.present().map_err(fail).map_err(error(&svg))?;
    }
    let root = BitMapBackend::new(&png, figure.size()).into_drawing_area();
    figure.draw(&root).map_err(error(&png))?;
    root.present().map_err(fail).map_err(error(&png))?;
    Ok(())
}

/// A mean and its standard error, where there is one.
type MeanSe = Option<(f64, f64)>;

/// One panel of bars: a group's conditions, each with a mean ± se and optionally an inner
/// (shaded) mean ± se.
struct Panel {
    title: String,
    /// Condition, value, inner value.
    bars: Vec<(String, MeanSe, MeanSe)>,
}

struct Bars {
    title: String,
    y_label: String,
    /// Upper end of the y axis when fixed (fractions: 1).
    y_max: Option<f64>,
    panels: Vec<Panel>,
}

const BAR: RGBColor = RGBColor(0x4c, 0x72, 0xb0);
const SHADE: RGBColor = RGBColor(0x1f, 0x3a, 0x68);

impl Figure for Bars {
    fn size(&self) -> (u32, u32) {
        (
            u32::try_from(360 * self.panels.len().max(1)).unwrap_or(1440),
            420,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn {
        root.fill(&WHITE).map_err(fail)?;
        let root = root.titled(&self.title, ("sans-serif", 20)).map_err(fail)?;
        let top = self
            .panels
            .iter()
            .flat_map(|p| p.bars.iter())
            .filter_map(|(_, v, _)| v.map(|(m, se)| m + se))
            .fold(0.0_f64, f64::max);
        let y_max = self.y_max.unwrap_or((top * 1.15).max(1e-6));
        for (area, panel) in root
            .split_evenly((1, self.panels.len().max(1)))
            .iter()
            .zip(&self.panels)
        {
            // A segmented range over 0..=last has one segment per bar.
            let last = u32::try_from(panel.bars.len().saturating_sub(1)).unwrap_or(0);
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, ("sans-serif", 16))
                .margin(8)
                .x_label_area_size(60)
                .y_label_area_size(48)
                .build_cartesian_2d((0..last).into_segmented(), 0.0..y_max)
                .map_err(fail)?;
            let names: Vec<&str> = panel.bars.iter().map(|(c, _, _)| c.as_str()).collect();
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(names.len())
                .x_label_formatter(&|v| match v {
                    SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => names
                        .get(*i as usize)
                        .map_or_else(String::new, |s| (*s).to_owned()),
                    SegmentValue::Last => String::new(),
                })
                .x_label_style(("sans-serif", 12))
                .y_desc(&self.y_label)
                .draw()
                .map_err(fail)?;
            for (i, (_, value, inner)) in (0u32..).zip(&panel.bars) {
                let bar = |v: f64, color: RGBColor, side: u32| {
                    let mut r = Rectangle::new(
                        [
                            (SegmentValue::Exact(i), 0.0),
                            (SegmentValue::Exact(i + 1), v),
                        ],
                        color.filled(),
                    );
                    r.set_margin(0, 0, side, side);
                    r
                };
                if let Some((m, se)) = value {
                    chart.draw_series([bar(*m, BAR, 8)]).map_err(fail)?;
                    if let Some((im, _)) = inner {
                        chart.draw_series([bar(*im, SHADE, 16)]).map_err(fail)?;
                    }
                    let x = SegmentValue::CenterOf(i);
                    chart
                        .draw_series([PathElement::new(
                            vec![(x.clone(), m - se), (x, m + se)],
                            BLACK.stroke_width(2),
                        )])
                        .map_err(fail)?;
                }
            }
        }
        Ok(())
    }
}

fn metric_of(g: &GroupAnalysis, name: &str) -> Vec<(String, Option<(f64, f64)>)> {
    g.metrics
        .iter()
        .find(|m| m.metric == name)
        .map(|m| m.by_condition.clone())
        .unwrap_or_default()
}

fn bars(analysis: &[GroupAnalysis], metric: &str, inner: Option<&str>) -> Vec<Panel> {
    analysis
        .iter()
        .map(|g| {
            let inner: Vec<Option<(f64, f64)>> = inner.map_or_else(Vec::new, |i| {
                metric_of(g, i).into_iter().map(|(_, v)| v).collect()
            });
            Panel {
                title: g.group.name.clone(),
                bars: metric_of(g, metric)
                    .into_iter()
                    .enumerate()
                    // Conditions without the measure get no bar.
                    .filter(|(_, (_, v))| v.is_some())
                    .map(|(k, (c, v))| (c, v, inner.get(k).copied().flatten()))
                    .collect(),
            }
        })
        .collect()
}

/// Kelly's colours of maximum contrast (K. L. Kelly, "Twenty-two colors of maximum contrast",
/// 1965), without white, black (the belief plot's true goal) and grey (its minor goals).
const DISTINCT: [(u8, u8, u8); 19] = [
    (0, 103, 165),
    (243, 132, 0),
    (0, 136, 86),
    (190, 0, 50),
    (135, 86, 146),
    (243, 195, 0),
    (161, 202, 241),
    (230, 143, 172),
    (136, 45, 23),
    (141, 182, 0),
    (96, 78, 151),
    (246, 166, 0),
    (179, 68, 108),
    (194, 178, 128),
    (249, 147, 121),
    (220, 211, 0),
    (101, 69, 34),
    (226, 88, 34),
    (43, 61, 38),
];

/// The `k`-th of [`DISTINCT`], or `None` past them.
fn distinct_colour(k: usize) -> Option<RGBAColor> {
    DISTINCT
        .get(k)
        .map(|&(r, g, b)| RGBColor(r, g, b).to_rgba())
}

/// A legend of lines beside a chart: one short line and a name per entry.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, RGBAColor)],
) -> Drawn {
    for (i, (name, color)) in (0i32..).zip(entries) {
        let y = 40 + 18 * i;
        area.draw(&PathElement::new(
            vec![(6, y), (26, y)],
            color.stroke_width(2),
        ))
        .map_err(fail)?;
        area.draw(&Text::new(name.as_str(), (32, y - 7), ("sans-serif", 12)))
            .map_err(fail)?;
    }
    Ok(())
}

struct Curve {
    /// Per condition: per repetition (total, control) means.
    lines: Vec<(String, Vec<(f64, f64)>)>,
    scene: String,
}

impl Figure for Curve {
    fn size(&self) -> (u32, u32) {
        (860, 420)
    }

    fn draw<DB: DrawingBackend>(&self, outer: &DrawingArea<DB, Shift>) -> Drawn {
        outer.fill(&WHITE).map_err(fail)?;
        // The legend beside the chart, never over its lines.
        let (root, legend) = outer.split_horizontally(self.size().0 - 150);
        let root = &root;
        let reps = self.lines.iter().map(|(_, v)| v.len()).max().unwrap_or(1);
        let top = self
            .lines
            .iter()
            .flat_map(|(_, v)| v.iter().map(|p| p.0))
            .fold(1.0_f64, f64::max);
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!(
                    "{}: time over repetitions (solid total, dashed control)",
                    self.scene
                ),
                ("sans-serif", 18),
            )
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.8..(reps as f64 + 0.2), 0.0..top * 1.15)
            .map_err(fail)?;
        chart
            .configure_mesh()
            .x_labels(reps)
            .x_label_formatter(&|x| format!("{x:.0}"))
            .x_desc("repetition")
            .y_desc("time (s)")
            .draw()
            .map_err(fail)?;
        let mut entries = Vec::with_capacity(self.lines.len());
        for (k, (name, values)) in self.lines.iter().enumerate() {
            let color = distinct_colour(k).unwrap_or_else(|| Palette99::pick(k).to_rgba());
            entries.push((name.clone(), color));
            let points: Vec<(f64, f64)> = (1..)
                .map(f64::from)
                .zip(values.iter().map(|v| v.0))
                .collect();
            chart
                .draw_series(LineSeries::new(points, color.stroke_width(2)))
                .map_err(fail)?;
            let control: Vec<(f64, f64)> = (1..)
                .map(f64::from)
                .zip(values.iter().map(|v| v.1))
                .collect();
            for w in control.windows(2) {
                chart
                    .draw_series(DashedLineSeries::new(w.to_vec(), 6, 4, color.into()))
                    .map_err(fail)?;
            }
        }
        draw_legend(&legend, &entries)
    }
}

struct BeliefPlot {
    samples: Vec<BeliefSample>,
    title: String,
}

impl Figure for BeliefPlot {
    fn size(&self) -> (u32, u32) {
        (1100, 560)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn {
        root.fill(&WHITE).map_err(fail)?;
        let (plots, legend) = root.split_horizontally(self.size().0 - 230);
        let (upper, lower) = plots.split_vertically(420);
        let end = self.samples.last().map_or(1.0, |s| s.t_s).max(1.0);
        let mut chart = ChartBuilder::on(&upper)
            .caption(&self.title, ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(20)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..end, 0.0..1.0)
            .map_err(fail)?;
        chart
            .configure_mesh()
            .y_desc("weight")
            .draw()
            .map_err(fail)?;
        let mut goals: Vec<&str> = Vec::new();
        let mut entries: Vec<(String, RGBAColor)> = Vec::new();
        for s in &self.samples {
            if !goals.contains(&s.goal.as_str()) {
                goals.push(&s.goal);
            }
        }
        // Colours go to the goals that matter (peak ≥ 0.3), in order, so no two of them share
        // one; past the palette's end they are grey like the rest.
        let mut highlighted = 0;
        for goal in &goals {
            let peak = self
                .samples
                .iter()
                .filter(|s| s.goal == *goal)
                .map(|s| s.weight)
                .fold(0.0, f64::max);
            // A line per stretch of time the goal was in the set.
            let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
            let mut last_t = f64::NEG_INFINITY;
            for s in self.samples.iter().filter(|s| s.goal == *goal) {
                if s.t_s - last_t > 0.35 {
                    runs.push(Vec::new());
                }
                if let Some(run) = runs.last_mut() {
                    run.push((s.t_s, s.weight));
                }
                last_t = s.t_s;
            }
            let colour = if peak >= 0.3 {
                highlighted += 1;
                distinct_colour(highlighted - 1)
            } else {
                None
            };
            let color = colour.unwrap_or(RGBAColor(160, 160, 160, 0.6));
            for run in runs {
                chart
                    .draw_series(LineSeries::new(run, color.stroke_width(2)))
                    .map_err(fail)?;
            }
            if colour.is_some() {
                entries.push(((*goal).to_owned(), color));
            }
        }
        // The true goal's weight (0 while it is not in the set).
        let mut truth: Vec<(f64, f64)> = Vec::new();
        for s in &self.samples {
            if truth.last().is_none_or(|l| l.0 < s.t_s) {
                truth.push((s.t_s, 0.0));
            }
            if s.goal == s.true_goal
                && let Some(l) = truth.last_mut()
            {
                l.1 = s.weight;
            }
        }
        chart
            .draw_series(DashedLineSeries::new(truth, 4, 3, BLACK.stroke_width(1)))
            .map_err(fail)?;
        chart
            .draw_series([PathElement::new(
                vec![(0.0, 0.8), (end, 0.8)],
                RED.mix(0.5).stroke_width(1),
            )])
            .map_err(fail)?;
        entries.push(("the true goal's weight".to_owned(), BLACK.to_rgba()));
        entries.push(("0.8: help starts".to_owned(), RED.mix(0.5)));
        entries.push((
            "(grey: the other goals)".to_owned(),
            RGBAColor(160, 160, 160, 0.6),
        ));
        draw_legend(&legend, &entries)?;
        self.draw_alpha(&lower, end)
    }
}

impl BeliefPlot {
    fn draw_alpha<DB: DrawingBackend>(&self, lower: &DrawingArea<DB, Shift>, end: f64) -> Drawn {
        let mut alpha = ChartBuilder::on(lower)
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..end, 0.0..1.0)
            .map_err(fail)?;
        alpha
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc("α")
            .y_labels(3)
            .draw()
            .map_err(fail)?;
        let mut points: Vec<(f64, f64)> = Vec::new();
        for s in &self.samples {
            if points.last().is_none_or(|l| l.0 < s.t_s) {
                points.push((s.t_s, s.alpha));
            }
        }
        alpha
            .draw_series(LineSeries::new(points, SHADE.stroke_width(2)))
            .map_err(fail)?;
        Ok(())
    }
}

/// A bar figure: file name, title, axis, the metric and the one shaded inside it.
struct BarFigure {
    name: &'static str,
    title: &'static str,
    y_label: &'static str,
    metric: &'static str,
    inner: Option<&'static str>,
    y_max: Option<f64>,
}

const BAR_FIGURES: [BarFigure; 4] = [
    BarFigure {
        name: "time",
        title: "time per task: total, control shaded",
        y_label: "s",
        metric: "total_time_s",
        inner: Some("control_time_s"),
        y_max: None,
    },
    BarFigure {
        name: "success",
        title: "task success",
        y_label: "fraction of tasks",
        metric: "success_rate",
        inner: None,
        y_max: Some(1.0),
    },
    BarFigure {
        name: "goal_accuracy",
        title: "goal-prediction accuracy",
        y_label: "fraction of time",
        metric: "goal_accuracy",
        inner: None,
        y_max: Some(1.0),
    },
    BarFigure {
        name: "assist_inference",
        title: "assistance / inference time",
        y_label: "ratio",
        metric: "assist_inference_ratio",
        inner: None,
        y_max: None,
    },
];

/// Draws every plot into `dir`; returns their names (each as `NAME.svg` and `NAME.png`).
///
/// # Errors
/// [`EvalError::Plot`] naming the file.
pub fn draw_all(
    dir: &Path,
    analysis: &[GroupAnalysis],
    rows: &[SummaryRow],
    conditions: &[String],
    belief: (&[BeliefSample], &str),
) -> Result<Vec<&'static str>> {
    let mut names = Vec::new();
    for f in BAR_FIGURES {
        let (name, title, y_label, y_max) = (f.name, f.title, f.y_label, f.y_max);
        let panels = bars(analysis, f.metric, f.inner);
        if panels.iter().all(|p| p.bars.is_empty()) {
            continue;
        }
        let figure = Bars {
            title: title.to_owned(),
            y_label: y_label.to_owned(),
            y_max,
            panels,
        };
        render(dir, name, &figure)?;
        names.push(name);
    }
    if let Some(scene) = rows.iter().find(|r| r.ood).map(|r| r.scene.clone()) {
        let lines = conditions
            .iter()
            .map(|c| {
                let mut reps: Vec<&SummaryRow> = rows
                    .iter()
                    .filter(|r| r.scene == scene && r.condition == *c)
                    .collect();
                reps.sort_by_key(|r| r.repetition);
                let values = reps
                    .iter()
                    .map(|r| (r.total_time_s, r.control_time_s))
                    .collect();
                (c.clone(), values)
            })
            .filter(|(_, v): &(String, Vec<(f64, f64)>)| !v.is_empty())
            .collect();
        render(dir, "learning", &Curve { lines, scene })?;
        names.push("learning");
    }
    let reliability = calibration::Reliability::of(analysis);
    if !reliability.is_empty() {
        render(dir, "calibration", &reliability)?;
        names.push("calibration");
    }
    if !belief.0.is_empty() {
        let figure = BeliefPlot {
            samples: belief.0.to_vec(),
            title: belief.1.to_owned(),
        };
        render(dir, "belief", &figure)?;
        names.push("belief");
    }
    Ok(names)
}

/// Draws `sweep.svg` and `sweep.png` into `dir`: each condition's control-time saving against
/// teleop's over the values of `param`.
///
/// # Errors
/// [`EvalError::Plot`] naming the file.
pub fn draw_sweep(dir: &Path, param: &str, points: &[crate::sweep::SweepPoint]) -> Result<()> {
    render(dir, "sweep", &sweep::Sweep::of(param, points))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 15: belief.png gave two goals one colour; the palette's lines differ, and none is
    /// the black of the true goal's line or the grey of the minor goals.
    #[test]
    fn the_first_lines_get_colours_of_their_own() {
        let colours: Vec<RGBAColor> = (0..DISTINCT.len()).filter_map(distinct_colour).collect();
        assert_eq!(colours.len(), 19);
        assert!(distinct_colour(DISTINCT.len()).is_none());
        for (i, a) in colours.iter().enumerate() {
            assert_ne!((a.0, a.1, a.2), (0, 0, 0), "line {i} is black");
            assert!(!(a.0 == a.1 && a.1 == a.2), "line {i} is grey");
            for b in &colours[i + 1..] {
                assert_ne!((a.0, a.1, a.2), (b.0, b.1, b.2));
            }
        }
    }
}
