//! The paper's Fig. 3 (`afford sinus`): a sinusoidal success probability learned from
//! Bernoulli trials, drawn with the posterior mean, a 90% credible band and the posterior
//! densities.

use afford_learner::synthetic::{sinus, sinus_probability};
use afford_learner::{Dataset, Fit, FitParams, Posterior, SmoothedBeta};
use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::fmt::Write as _;

use super::{FONT, Figure, png, svg};

/// The plotted range of x (wider than the data, to show the fall back to the prior).
const X_RANGE: (f64, f64) = (-2.0, 4.0);
/// Grid points of the curves.
const GRID: usize = 601;
/// Columns and rows of the density heat map.
const HEAT_CELLS: (usize, usize) = (150, 100);
/// Lower and upper quantiles of the credible band.
const BAND: (f64, f64) = (0.05, 0.95);
/// Size of both figures in pixels.
const SIZE: (u32, u32) = (900, 540);

/// The curves along x: truth, posterior mean and band.
struct Curve {
    x: f64,
    truth: f64,
    posterior: Posterior,
    lower: f64,
    upper: f64,
}

/// The study: `n` seeded points on [-1, 3], the fitted model and its curves along x.
pub struct Sinus {
    /// The training points.
    pub data: Dataset,
    /// The bandwidth fit (its model, weight and loss).
    pub fit: Fit,
    curves: Vec<Curve>,
}

impl Sinus {
    /// Draws `n` points with `seed`, fits the bandwidth from the same seed and computes the
    /// curves on a grid of x.
    pub fn new(n: usize, seed: u64) -> Result<Self> {
        let data = sinus(n, seed);
        let fit = FitParams::default().seed(seed).fit(&data)?;
        let model = &fit.model;
        let curves: Vec<Curve> = (0..GRID)
            .map(|i| {
                let x = X_RANGE.0 + (X_RANGE.1 - X_RANGE.0) * i as f64 / (GRID - 1) as f64;
                let posterior = model.posterior(&[x]);
                Curve {
                    x,
                    truth: sinus_probability(x),
                    posterior,
                    lower: posterior.quantile(BAND.0),
                    upper: posterior.quantile(BAND.1),
                }
            })
            .collect();
        Ok(Self { data, fit, curves })
    }

    /// The files of the study by name: `sinus.csv` (the curves), `sinus.png`/`.svg` (Fig. 3a)
    /// and `posterior.png`/`.svg` (Fig. 3b).
    pub fn files(&self) -> Result<[(&'static str, Vec<u8>); 5]> {
        let curves = CurvesFigure(self);
        let densities = DensitiesFigure(self);
        Ok([
            ("sinus.csv", curves_csv(&self.curves).into_bytes()),
            ("sinus.png", png(&curves)?),
            ("sinus.svg", svg(&curves)?.into_bytes()),
            ("posterior.png", png(&densities)?),
            ("posterior.svg", svg(&densities)?.into_bytes()),
        ])
    }
}

/// Fig. 3a of a study.
struct CurvesFigure<'a>(&'a Sinus);

impl Figure for CurvesFigure<'_> {
    fn size(&self) -> (u32, u32) {
        SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        draw_curves(root, &self.0.curves, &self.0.data)
    }
}

/// Fig. 3b of a study.
struct DensitiesFigure<'a>(&'a Sinus);

impl Figure for DensitiesFigure<'_> {
    fn size(&self) -> (u32, u32) {
        SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        draw_densities(root, &self.0.fit.model, &self.0.curves)
    }
}

fn curves_csv(curves: &[Curve]) -> String {
    let mut out = String::from("x,p_true,mean,lower,upper,alpha,beta\n");
    for c in curves {
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{}",
            c.x,
            c.truth,
            c.posterior.mean(),
            c.lower,
            c.upper,
            c.posterior.alpha,
            c.posterior.beta
        );
    }
    out
}

fn plot_err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing failed: {e:?}")
}

/// A white chart over x ∈ `X_RANGE` and p ∈ `p_range`, with the two figures' caption style,
/// margin and label areas.
fn chart_over_x<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    p_range: std::ops::Range<f64>,
) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>> {
    area.fill(&WHITE).map_err(plot_err)?;
    ChartBuilder::on(area)
        .caption(caption, (FONT, 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(X_RANGE.0..X_RANGE.1, p_range)
        .map_err(plot_err)
}

/// Fig. 3a: true p, observations, posterior mean and the 90% band.
fn draw_curves<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    curves: &[Curve],
    data: &Dataset,
) -> Result<()> {
    let mut chart = chart_over_x(
        area,
        "Smoothed Beta on p(x) = 0.5 + 0.4 sin 2x",
        -0.05..1.05,
    )?;
    chart
        .configure_mesh()
        .x_desc("x")
        .y_desc("p")
        .label_style((FONT, 14))
        .draw()
        .map_err(plot_err)?;
    let band: Vec<(f64, f64)> = curves
        .iter()
        .map(|c| (c.x, c.lower))
        .chain(curves.iter().rev().map(|c| (c.x, c.upper)))
        .collect();
    chart
        .draw_series(std::iter::once(Polygon::new(band, RED.mix(0.18).filled())))
        .map_err(plot_err)?
        .label("90% credible band")
        .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 18, y + 5)], RED.mix(0.18).filled()));
    chart
        .draw_series(LineSeries::new(
            curves.iter().map(|c| (c.x, c.truth)),
            BLUE.stroke_width(2),
        ))
        .map_err(plot_err)?
        .label("true p")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], BLUE.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(
            curves.iter().map(|c| (c.x, c.posterior.mean())),
            RED.stroke_width(2),
        ))
        .map_err(plot_err)?
        .label("posterior mean")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], RED.stroke_width(2)));
    chart
        .draw_series(
            curves
                .iter()
                .step_by(30)
                .map(|c| Circle::new((c.x, c.posterior.mean()), 3, RED.filled())),
        )
        .map_err(plot_err)?;
    let points = || data.x.iter().zip(&data.successes);
    chart
        .draw_series(
            points()
                .filter(|(_, s)| **s > 0.0)
                .map(|(&x, _)| Circle::new((x, 1.0), 3, BLUE.stroke_width(1))),
        )
        .map_err(plot_err)?
        .label("success")
        .legend(|(x, y)| Circle::new((x + 9, y), 3, BLUE.stroke_width(1)));
    chart
        .draw_series(
            points()
                .filter(|(_, s)| **s <= 0.0)
                .map(|(&x, _)| Cross::new((x, 0.0), 3, BLUE.stroke_width(1))),
        )
        .map_err(plot_err)?
        .label("failure")
        .legend(|(x, y)| Cross::new((x + 9, y), 3, BLUE.stroke_width(1)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .label_font((FONT, 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(plot_err)?;
    area.present().map_err(plot_err)
}

/// Fig. 3b: the posterior Beta density along x as a heat map (each column scaled to its own
/// maximum, so a broad prior column and a sharp data column both show their shape), with the
/// posterior mean on top.
fn draw_densities<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    model: &SmoothedBeta,
    curves: &[Curve],
) -> Result<()> {
    let mut chart = chart_over_x(area, "Posterior Beta densities along x", 0.0..1.0)?;
    chart
        .configure_mesh()
        .x_desc("x")
        .y_desc("p")
        .label_style((FONT, 14))
        .disable_mesh()
        .draw()
        .map_err(plot_err)?;
    let (cols, rows) = HEAT_CELLS;
    let dx = (X_RANGE.1 - X_RANGE.0) / cols as f64;
    let dp = 1.0 / rows as f64;
    let mut cells = Vec::with_capacity(cols * rows);
    for c in 0..cols {
        let x0 = X_RANGE.0 + c as f64 * dx;
        let posterior = model.posterior(&[x0 + 0.5 * dx]);
        let densities: Vec<f64> = (0..rows)
            .map(|r| posterior.density((r as f64 + 0.5) * dp))
            .collect();
        let top = densities.iter().fold(0.0_f64, |m, &v| m.max(v));
        for (r, density) in densities.iter().enumerate() {
            let level = if top > 0.0 { density / top } else { 0.0 };
            let y0 = r as f64 * dp;
            cells.push(Rectangle::new(
                [(x0, y0), (x0 + dx, y0 + dp)],
                heat_color(level).filled(),
            ));
        }
    }
    chart.draw_series(cells).map_err(plot_err)?;
    chart
        .draw_series(LineSeries::new(
            curves.iter().map(|c| (c.x, c.posterior.mean())),
            WHITE.stroke_width(2),
        ))
        .map_err(plot_err)?;
    area.present().map_err(plot_err)
}

/// A white → orange → dark red ramp for a level in [0, 1].
fn heat_color(level: f64) -> RGBColor {
    let l = level.clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64, t: f64| (a + (b - a) * t).round() as u8;
    if l < 0.5 {
        let t = l / 0.5;
        RGBColor(
            lerp(255.0, 250.0, t),
            lerp(255.0, 150.0, t),
            lerp(255.0, 40.0, t),
        )
    } else {
        let t = (l - 0.5) / 0.5;
        RGBColor(
            lerp(250.0, 120.0, t),
            lerp(150.0, 0.0, t),
            lerp(40.0, 20.0, t),
        )
    }
}
