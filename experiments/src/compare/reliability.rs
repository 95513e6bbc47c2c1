//! Calibration you can see: each run's reliability bins at its last checkpoint (`reliability.csv` in its folder), pooled over an entry's seeds into one reliability diagram per battery (`figures/reliability_<battery>.png`/`.svg`, a panel per entry).
//!
//! The bins are [`ECE_BINS`] equal-width bins of the posterior mean, computed where the models
//! are scored ([`super::battery::Battery::calibration`], the same means and truths as the
//! ECE). A run stores per battery and bin the count and the sums of means and of true p, so
//! an entry's seeds pool exactly: a panel shows, per bin, the pooled mean prediction against
//! the pooled mean true p (the diagonal is perfect calibration) and the bin's count.

use anyhow::{Context, Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

use super::battery::evaluate::{CalibrationBin, ECE_BINS};
use super::curves::colour;
use crate::figures::{FONT, Figure, write_png_svg};
use crate::io::write_atomic;

/// A finished run's reliability bins at its last checkpoint, beside its `checkpoints.csv`
/// (written before it, as the per-object rows are).
pub const RELIABILITY_FILE: &str = "reliability.csv";

/// One row of a run's `reliability.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BinRow {
    /// The battery's name.
    pub battery: String,
    /// The bin, 0 to [`ECE_BINS`] − 1: posterior means in [bin/10, (bin+1)/10).
    pub bin: usize,
    /// Candidates in the bin.
    pub count: u64,
    /// Sum of their posterior means.
    pub sum_predicted: f64,
    /// Sum of their true p.
    pub sum_true: f64,
}

impl BinRow {
    /// The rows of `bins` of battery `battery`, every bin (empty ones too).
    pub fn of(battery: &str, bins: &[CalibrationBin; ECE_BINS]) -> Vec<Self> {
        bins.iter()
            .enumerate()
            .map(|(bin, b)| Self {
                battery: battery.to_string(),
                bin,
                count: b.count,
                sum_predicted: b.predicted,
                sum_true: b.truth,
            })
            .collect()
    }
}

/// The bins of one run of an entry.
#[derive(Debug, Clone, PartialEq)]
pub struct RunBins {
    /// The entry's name.
    pub strategy: String,
    /// The run's seed.
    pub seed: u64,
    /// Its rows.
    pub rows: Vec<BinRow>,
}

/// Writes a run's `reliability.csv` atomically.
pub fn write_bins(path: &Path, rows: &[BinRow]) -> Result<()> {
    let mut writer = csv::Writer::from_writer(Vec::new());
    for row in rows {
        writer.serialize(row)?;
    }
    write_atomic(path, &writer.into_inner().context("cannot render CSV")?)
}

/// Reads a run's `reliability.csv`; none for a run folder written before runs had one.
pub fn read_bins(path: &Path) -> Result<Vec<BinRow>> {
    if !path.exists() {
        return Ok(Vec::new());
    }
    let mut reader =
        csv::Reader::from_path(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let rows = reader
        .deserialize()
        .collect::<std::result::Result<Vec<BinRow>, _>>()
        .with_context(|| format!("{}: not a reliability table", path.display()))?;
    if let Some(bad) = rows
        .iter()
        .find(|r| r.bin >= ECE_BINS || !r.sum_predicted.is_finite() || !r.sum_true.is_finite())
    {
        anyhow::bail!(
            "{}: bin {} of battery {}: not a bin below {ECE_BINS} with finite sums",
            path.display(),
            bad.bin,
            bad.battery
        );
    }
    Ok(rows)
}

/// The pooled bins of every entry of `strategies` (in their order) on `battery`: the sums of
/// its runs' bins; an entry without bins there is left out.
pub fn pooled(
    runs: &[RunBins],
    strategies: &[String],
    battery: &str,
) -> Vec<(usize, [CalibrationBin; ECE_BINS])> {
    strategies
        .iter()
        .enumerate()
        .filter_map(|(i, s)| {
            let mut bins = [CalibrationBin::default(); ECE_BINS];
            let mut any = false;
            for row in runs
                .iter()
                .filter(|r| r.strategy == *s)
                .flat_map(|r| &r.rows)
                .filter(|r| r.battery == battery)
            {
                any = true;
                let b = &mut bins[row.bin];
                b.count += row.count;
                b.predicted += row.sum_predicted;
                b.truth += row.sum_true;
            }
            any.then_some((i, bins))
        })
        .collect()
}

/// The batteries that `runs` hold bins of, in order of first appearance.
pub fn batteries(runs: &[RunBins]) -> Vec<String> {
    let mut names: Vec<String> = Vec::new();
    for row in runs.iter().flat_map(|r| &r.rows) {
        if !names.contains(&row.battery) {
            names.push(row.battery.clone());
        }
    }
    names
}

/// The file stem of a battery's reliability diagram.
pub fn file_stem(battery: &str) -> String {
    let safe: String = battery
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    format!("reliability_{safe}")
}

/// Panels per row of a figure.
const COLUMNS: usize = 4;
/// A panel's size in pixels.
const PANEL: (u32, u32) = (360, 380);

/// One battery's reliability diagram: a panel per entry.
pub struct Diagram<'a> {
    /// The battery's name.
    pub battery: &'a str,
    /// The trial count of the last checkpoint.
    pub trials: u64,
    /// Entries in legend order.
    pub strategies: &'a [String],
    /// Every run's bins.
    pub runs: &'a [RunBins],
}

impl Diagram<'_> {
    /// Writes `<dir>/reliability_<battery>.png` and `.svg` atomically and returns their paths.
    pub fn write(&self, dir: &Path) -> Result<[PathBuf; 2]> {
        write_png_svg(self, dir, &file_stem(self.battery))
    }

    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        name: &str,
        c: RGBColor,
        bins: &[CalibrationBin; ECE_BINS],
    ) -> Result<()> {
        let fail = |e: &dyn std::fmt::Display| anyhow!("{e}");
        let total: u64 = bins.iter().map(|b| b.count).sum();
        let gap: f64 = bins.iter().map(|b| (b.predicted - b.truth).abs()).sum();
        let ece = gap / total.max(1) as f64;
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{name} (pooled ECE {ece:.3})"), (FONT, 15))
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(44)
            .build_cartesian_2d(0.0..1.0f64, 0.0..1.0f64)
            .map_err(|e| fail(&e))?;
        chart
            .configure_mesh()
            .x_desc("predicted p (posterior mean)")
            .y_desc("true p")
            .x_labels(6)
            .y_labels(6)
            .x_label_formatter(&|x| format!("{x:.1}"))
            .y_label_formatter(&|y| format!("{y:.1}"))
            .label_style((FONT, 12))
            .axis_desc_style((FONT, 13))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| fail(&e))?;
        // The bins' shares of the candidates as grey bars along the bottom (the tallest a
        // quarter of the panel), each with its count.
        let most = bins.iter().map(|b| b.count).max().unwrap_or(0).max(1) as f64;
        let width = 1.0 / ECE_BINS as f64;
        chart
            .draw_series(
                bins.iter()
                    .enumerate()
                    .filter(|(_, b)| b.count > 0)
                    .map(|(k, b)| {
                        let x = k as f64 * width;
                        let height = 0.25 * b.count as f64 / most;
                        Rectangle::new(
                            [(x + 0.1 * width, 0.0), (x + 0.9 * width, height)],
                            RGBColor(190, 190, 190).filled(),
                        )
                    }),
            )
            .map_err(|e| fail(&e))?;
        chart
            .draw_series(
                bins.iter()
                    .enumerate()
                    .filter(|(_, b)| b.count > 0)
                    .map(|(k, b)| {
                        let height = 0.25 * b.count as f64 / most;
                        Text::new(
                            b.count.to_string(),
                            (k as f64 * width + 0.1 * width, height + 0.05),
                            (FONT, 10).into_font().color(&BLACK),
                        )
                    }),
            )
            .map_err(|e| fail(&e))?;
        chart
            .draw_series(DashedLineSeries::new(
                [(0.0, 0.0), (1.0, 1.0)],
                6,
                4,
                BLACK.stroke_width(1),
            ))
            .map_err(|e| fail(&e))?;
        let points: Vec<(f64, f64)> = bins
            .iter()
            .filter(|b| b.count > 0)
            .map(|b| (b.predicted / b.count as f64, b.truth / b.count as f64))
            .collect();
        chart
            .draw_series(LineSeries::new(points.iter().copied(), c.stroke_width(2)))
            .map_err(|e| fail(&e))?;
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 4, c.filled())))
            .map_err(|e| fail(&e))?;
        Ok(())
    }
}

impl Figure for Diagram<'_> {
    fn size(&self) -> (u32, u32) {
        let panels = pooled(self.runs, self.strategies, self.battery).len();
        let columns = panels.clamp(1, COLUMNS);
        let rows = panels.div_ceil(COLUMNS).max(1);
        (PANEL.0 * columns as u32, PANEL.1 * rows as u32 + 40)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let fail =
            |e: &dyn std::fmt::Display| anyhow!("cannot draw reliability_{}: {e}", self.battery);
        root.fill(&WHITE).map_err(|e| fail(&e))?;
        let title = format!(
            "battery {}: predicted vs true p after {} trials, each entry's seeds pooled",
            self.battery, self.trials
        );
        let root = root.titled(&title, (FONT, 18)).map_err(|e| fail(&e))?;
        let entries = pooled(self.runs, self.strategies, self.battery);
        let rows = entries.len().div_ceil(COLUMNS).max(1);
        let columns = entries.len().clamp(1, COLUMNS);
        let panels = root.split_evenly((rows, columns));
        for ((i, bins), area) in entries.iter().zip(&panels) {
            self.panel(area, &self.strategies[*i], colour(*i), bins)
                .map_err(|e| fail(&e))?;
        }
        root.present().map_err(|e| fail(&e))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(strategy: &str, seed: u64, shift: f64) -> RunBins {
        let mut bins = [CalibrationBin::default(); ECE_BINS];
        for (k, b) in bins.iter_mut().enumerate().skip(2).take(5) {
            let centre = (k as f64 + 0.5) / 10.0;
            b.count = 10 + k as u64;
            b.predicted = centre * b.count as f64;
            b.truth = (centre - shift) * b.count as f64;
        }
        let mut rows = BinRow::of("novel", &bins);
        rows.extend(BinRow::of("known", &bins));
        RunBins {
            strategy: strategy.into(),
            seed,
            rows,
        }
    }

    #[test]
    fn bins_round_trip_and_pool_as_sums() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(RELIABILITY_FILE);
        let a = run("random", 0, 0.1);
        write_bins(&path, &a.rows).unwrap();
        assert_eq!(read_bins(&path).unwrap(), a.rows);
        assert!(
            read_bins(&dir.path().join("absent.csv"))
                .unwrap()
                .is_empty()
        );
        let runs = [a, run("random", 1, 0.0), run("greedy", 0, 0.05)];
        let strategies = [
            "random".to_string(),
            "greedy".to_string(),
            "ucb".to_string(),
        ];
        let pooled = pooled(&runs, &strategies, "novel");
        // ucb has no bins: no panel.
        assert_eq!(pooled.iter().map(|(i, _)| *i).collect::<Vec<_>>(), [0, 1]);
        let random = &pooled[0].1;
        assert_eq!(random[2].count, 24);
        // Mean true p of the pooled bin: (0.15 · 12 + 0.25 · 12) / 24.
        assert!((random[2].truth / 24.0 - 0.2).abs() < 1e-12);
        assert_eq!(random[0], CalibrationBin::default());
        assert_eq!(batteries(&runs), ["novel", "known"]);
    }

    #[test]
    fn a_bad_row_is_refused_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(RELIABILITY_FILE);
        std::fs::write(
            &path,
            "battery,bin,count,sum_predicted,sum_true\nnovel,10,1,0.5,0.5\n",
        )
        .unwrap();
        let err = read_bins(&path).unwrap_err().to_string();
        assert!(
            err.contains("reliability.csv") && err.contains("bin 10"),
            "{err}"
        );
    }

    #[test]
    fn diagrams_are_valid_png_and_svg() {
        let dir = tempfile::tempdir().unwrap();
        let runs = [run("random", 0, 0.1), run("greedy", 0, 0.0)];
        let strategies = ["random".to_string(), "greedy".to_string()];
        let diagram = Diagram {
            battery: "novel",
            trials: 200,
            strategies: &strategies,
            runs: &runs,
        };
        let [png, svg] = diagram.write(dir.path()).unwrap();
        assert!(png.ends_with("reliability_novel.png"));
        let image = image::open(&png).unwrap();
        assert_eq!((image.width(), image.height()), (2 * PANEL.0, PANEL.1 + 40));
        let mut colours: Vec<[u8; 3]> = image.to_rgb8().pixels().map(|p| p.0).collect();
        colours.sort_unstable();
        colours.dedup();
        assert!(colours.len() > 10);
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.starts_with("<svg") && text.trim_end().ends_with("</svg>"));
        assert!(
            text.contains("greedy (pooled ECE 0.000)"),
            "no greedy caption"
        );
        assert!(
            text.contains("random (pooled ECE 0.100)"),
            "no random caption"
        );
    }
}
