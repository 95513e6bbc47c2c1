//! Learning-curve figures: one per metric, a line per strategy with its confidence band across seeds, as PNG and SVG.

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

use super::aggregate::AggregateRow;
use crate::figures::{FONT, Figure, write_png_svg};
use crate::metrics::describe;

/// Figure size in pixels (PNG) and user units (SVG).
const SIZE: (u32, u32) = (960, 600);

/// Tableau 10: distinct colours that stay apart for up to ten strategies.
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The colour of the strategy at `index` in the legend order.
pub fn colour(index: usize) -> RGBColor {
    PALETTE[index % PALETTE.len()]
}

/// The file stem of a metric's figure (`eval/novel/greedy_p` → `curve_eval_novel_greedy_p`).
pub fn file_stem(metric: &str) -> String {
    let safe: String = metric
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    format!("curve_{safe}")
}

/// One learning-curve figure.
pub struct Curves<'a> {
    /// The metric drawn.
    pub metric: &'a str,
    /// The statistic drawn (`iqm` or `mean`).
    pub statistic: &'a str,
    /// Coverage of the bands (0.95).
    pub confidence: f64,
    /// Strategies in legend order.
    pub strategies: &'a [String],
    /// The aggregate rows (all metrics; the figure picks its own).
    pub rows: &'a [AggregateRow],
    /// A horizontal reference line with its label (a battery's noise floor on its `eval/<battery>/mse`).
    pub reference: Option<(f64, &'a str)>,
}

/// A strategy's curve: (trials, value, low, high) per checkpoint.
type Line = Vec<(f64, f64, f64, f64)>;

impl Curves<'_> {
    fn lines(&self) -> Vec<(usize, &String, Line)> {
        self.strategies
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let line: Line = self
                    .rows
                    .iter()
                    .filter(|r| {
                        r.strategy == *s && r.metric == self.metric && r.statistic == self.statistic
                    })
                    .filter(|r| r.value.is_finite())
                    .map(|r| (r.trials as f64, r.value, r.ci_low, r.ci_high))
                    .collect();
                (i, s, line)
            })
            .filter(|(_, _, line)| !line.is_empty())
            .collect()
    }

    /// Writes `<dir>/<stem>.png` and `<dir>/<stem>.svg` atomically and returns their paths.
    pub fn write(&self, dir: &Path) -> Result<[PathBuf; 2]> {
        write_png_svg(self, dir, &file_stem(self.metric))
    }
}

impl Figure for Curves<'_> {
    fn size(&self) -> (u32, u32) {
        SIZE
    }

    /// Draws the figure on `root`.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let fail = |e: &dyn std::fmt::Display| anyhow!("cannot draw {}: {e}", self.metric);
        root.fill(&WHITE).map_err(|e| fail(&e))?;
        let lines = self.lines();
        let points = lines.iter().flat_map(|(_, _, l)| l.iter());
        let x_max = points.clone().map(|p| p.0).fold(1.0, f64::max);
        let (mut y_min, mut y_max) = points
            .flat_map(|p| [p.1, p.2, p.3])
            .chain(self.reference.map(|r| r.0))
            .filter(|y| y.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| {
                (lo.min(y), hi.max(y))
            });
        if !y_min.is_finite() {
            (y_min, y_max) = (0.0, 1.0);
        }
        let pad = ((y_max - y_min) * 0.06).max(1e-3 * y_max.abs().max(1.0));
        let (y_lo, y_hi) = (y_min - pad, y_max + pad);
        // Enough decimals to tell the ticks (about ten over the range) apart.
        let decimals = (1.0 - (y_hi - y_lo).log10().floor()).clamp(0.0, 6.0) as usize;
        let seeds = self
            .rows
            .iter()
            .filter(|r| r.metric == self.metric && r.statistic == self.statistic)
            .map(|r| r.n)
            .max()
            .unwrap_or(0);
        let statistic = if self.statistic == "iqm" {
            "IQM"
        } else {
            "mean"
        };
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("{}: {}", self.metric, describe(self.metric)),
                (FONT, 20),
            )
            .margin(16)
            .margin_right(32)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(0.0..x_max, y_lo..y_hi)
            .map_err(|e| fail(&e))?;
        chart
            .configure_mesh()
            .x_desc("grasp trials")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| format!("{y:.decimals$}"))
            .y_desc(format!(
                "{statistic} over {seeds} seeds, {:.0}% bootstrap CI",
                self.confidence * 100.0
            ))
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| fail(&e))?;
        for (i, _, line) in &lines {
            let band: Vec<(f64, f64)> = line
                .iter()
                .map(|p| (p.0, p.3))
                .chain(line.iter().rev().map(|p| (p.0, p.2)))
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(
                    band,
                    colour(*i).mix(0.1).filled(),
                )))
                .map_err(|e| fail(&e))?;
        }
        for (i, name, line) in &lines {
            let c = colour(*i);
            chart
                .draw_series(LineSeries::new(
                    line.iter().map(|p| (p.0, p.1)),
                    c.stroke_width(2),
                ))
                .map_err(|e| fail(&e))?
                .label(name.as_str())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            chart
                .draw_series(line.iter().map(|p| Circle::new((p.0, p.1), 3, c.filled())))
                .map_err(|e| fail(&e))?;
        }
        if let Some((y, label)) = self.reference {
            chart
                .draw_series(DashedLineSeries::new(
                    [(0.0, y), (x_max, y)],
                    8,
                    6,
                    BLACK.stroke_width(1),
                ))
                .map_err(|e| fail(&e))?
                .label(label)
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(1))
                });
        }
        let falling = lines
            .iter()
            .filter(|(_, _, l)| l.len() > 1)
            .map(|(_, _, l)| l[l.len() - 1].1 - l[0].1)
            .sum::<f64>()
            < 0.0;
        chart
            .configure_series_labels()
            .position(if falling {
                SeriesLabelPosition::UpperRight
            } else {
                SeriesLabelPosition::LowerRight
            })
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| fail(&e))?;
        root.present().map_err(|e| fail(&e))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compare::aggregate::{aggregate, strategy_order, tests::synthetic};
    use crate::compare::config::AnalysisConfig;

    #[test]
    fn figures_are_valid_png_and_svg() {
        let dir = tempfile::tempdir().unwrap();
        let rows = synthetic(&["random", "greedy", "ucb-k1"], 4);
        let agg = aggregate(&rows, &AnalysisConfig::default());
        let strategies = strategy_order(&rows);
        let curves = Curves {
            metric: "eval/novel/mse",
            statistic: "iqm",
            confidence: 0.95,
            strategies: &strategies,
            rows: &agg,
            reference: Some((0.02, "battery noise floor")),
        };
        let [png, svg] = curves.write(dir.path()).unwrap();
        let image = image::open(&png).unwrap();
        assert_eq!((image.width(), image.height()), SIZE);
        // Not a blank page: several colours were drawn.
        let rgb = image.to_rgb8();
        let mut colours: Vec<[u8; 3]> = rgb.pixels().map(|p| p.0).collect();
        colours.sort_unstable();
        colours.dedup();
        assert!(colours.len() > 10);
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.starts_with("<svg"), "{}", &text[..40]);
        assert!(text.trim_end().ends_with("</svg>"));
        assert!(text.contains("ucb-k1") && text.contains("grasp trials"));
    }

    #[test]
    fn file_stems_are_safe() {
        assert_eq!(
            file_stem("eval/novel/greedy_p"),
            "curve_eval_novel_greedy_p"
        );
    }
}
