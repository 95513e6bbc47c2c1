//! The paper's Table II (grasps on the novel objects): its published numbers, our rows, and their CSV and Markdown forms.

use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

/// One row of the paper's Table II: catalogue name, the paper's label, mean predicted p and
/// observed success rate over its 5 grasps, as fractions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperRow {
    /// The catalogue name of the object.
    pub object: &'static str,
    /// The object as the paper names it.
    pub label: &'static str,
    /// Mean predicted p at the chosen points.
    pub predicted: f64,
    /// Observed success rate.
    pub observed: f64,
}

/// The paper's Table II ("results for 5 trials on test objects"), in its order.
pub const PAPER_TABLE2: [PaperRow; 9] = [
    paper("ball", "Ball", 0.91, 0.80),
    paper("pencil_box", "Pencil box", 0.84, 0.80),
    paper("plastic_cup", "Plastic cup", 0.80, 0.80),
    paper("tea_box_1", "Tea box 1", 0.87, 1.00),
    paper("tea_box_2", "Tea box 2", 0.86, 1.00),
    paper("bat", "Bat", 0.82, 0.80),
    paper("salt_shaker", "Salt shaker", 0.82, 0.00),
    paper("can", "Can", 0.64, 0.00),
    paper("basket", "Basket", 0.50, 0.80),
];

const fn paper(
    object: &'static str,
    label: &'static str,
    predicted: f64,
    observed: f64,
) -> PaperRow {
    PaperRow {
        object,
        label,
        predicted,
        observed,
    }
}

/// The paper's row for a catalogue object, if the paper tested it.
pub fn paper_row(object: &str) -> Option<&'static PaperRow> {
    PAPER_TABLE2.iter().find(|r| r.object == object)
}

/// One row of our Table II, as written to `table2.csv` (fractions in [0, 1]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table2Row {
    /// The catalogue name of the test object.
    pub object: String,
    /// Grasps at the chosen points (the paper: 5).
    pub trials: usize,
    /// Mean noise-aware predicted p at the chosen points.
    pub predicted: f64,
    /// Observed success rate over those grasps.
    pub observed: f64,
    /// Mean Monte-Carlo ground-truth p at the chosen points.
    pub truth: f64,
    /// Success rate of the same protocol repeated over many more scenes (default 100).
    pub observed_100: f64,
    /// The paper's mean predicted p (empty when the paper did not test the object).
    pub paper_predicted: Option<f64>,
    /// The paper's observed success rate (empty when the paper did not test the object).
    pub paper_observed: Option<f64>,
}

/// The rows as CSV with the header
/// `object,trials,predicted,observed,truth,observed_100,paper_predicted,paper_observed`.
pub fn to_csv(rows: &[Table2Row]) -> Result<Vec<u8>> {
    if rows.is_empty() {
        bail!("Table II has no rows");
    }
    let mut writer = csv::Writer::from_writer(Vec::new());
    for row in rows {
        writer.serialize(row)?;
    }
    writer.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

/// Parses `table2.csv` text back into rows (the inverse of [`to_csv`]).
pub fn from_csv(text: &str) -> Result<Vec<Table2Row>> {
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    Ok(reader
        .deserialize()
        .collect::<Result<Vec<Table2Row>, _>>()?)
}

/// A percentage with no decimals, or `–` when absent or undefined.
fn percent(value: Option<f64>) -> String {
    match value {
        Some(v) if v.is_finite() => format!("{:.0}%", 100.0 * v),
        _ => "–".to_string(),
    }
}

/// The rows as a Markdown table in percent, the paper's columns beside ours.
pub fn to_markdown(rows: &[Table2Row], grasps_label: &str) -> String {
    let mut out = format!(
        "| Object | Grasps | Predicted | Observed | Paper predicted | Paper observed | Truth p at chosen points | Observed over {grasps_label} |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|\n"
    );
    for row in rows {
        let label = paper_row(&row.object).map_or(row.object.as_str(), |p| p.label);
        out.push_str(&format!(
            "| {label} | {} | {} | {} | {} | {} | {} | {} |\n",
            row.trials,
            percent(Some(row.predicted)),
            percent(Some(row.observed)),
            percent(row.paper_predicted),
            percent(row.paper_observed),
            percent(Some(row.truth)),
            percent(Some(row.observed_100)),
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(object: &str, predicted: f64) -> Table2Row {
        let paper = paper_row(object);
        Table2Row {
            object: object.to_string(),
            trials: 5,
            predicted,
            observed: 0.6,
            truth: 0.1 + 0.2,
            observed_100: 0.57,
            paper_predicted: paper.map(|p| p.predicted),
            paper_observed: paper.map(|p| p.observed),
        }
    }

    #[test]
    fn csv_round_trips_exactly_with_the_documented_header() {
        let rows = vec![row("ball", 1.0 / 3.0), row("basket", 0.5), row("mug", 0.25)];
        let bytes = to_csv(&rows).unwrap();
        let text = String::from_utf8(bytes).unwrap();
        assert!(text.starts_with(
            "object,trials,predicted,observed,truth,observed_100,paper_predicted,paper_observed\n"
        ));
        assert_eq!(from_csv(&text).unwrap(), rows);
        assert!(to_csv(&[]).is_err());
    }

    #[test]
    fn markdown_is_in_percent_with_the_paper_beside() {
        let md = to_markdown(&[row("salt_shaker", 0.815), row("mug", 0.5)], "100 scenes");
        assert!(
            md.contains("| Salt shaker | 5 | 82% | 60% | 82% | 0% | 30% | 57% |"),
            "{md}"
        );
        assert!(md.contains("| mug | 5 | 50% | 60% | – | – |"), "{md}");
        assert!(md.contains("Observed over 100 scenes"));
    }

    #[test]
    fn the_paper_table_covers_the_nine_test_objects() {
        assert_eq!(PAPER_TABLE2.len(), 9);
        assert_eq!(paper_row("can").unwrap().predicted, 0.64);
        assert_eq!(paper_row("basket").unwrap().observed, 0.80);
        assert!(paper_row("blue_ball").is_none());
    }
}
