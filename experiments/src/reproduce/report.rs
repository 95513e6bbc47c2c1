//! Step 5: `features.csv` and `report.md`, which links every table and picture and reads the numbers against the paper's.

use afford_agent::{Reason, TrialRecord};
use anyhow::Result;
use std::fmt::Write as _;

use super::config::ReproduceConfig;
use super::figures::MapsReport;
use super::table::Table2;
use super::table2::{PAPER_TABLE2, paper_row, to_markdown};
use super::{ActiveFeature, FitReport, Summary, mean};

/// The paper's number of active features ("in average 12").
const PAPER_ACTIVE: usize = 12;
/// How far (in probability) a prediction may miss the truth and still count as calibrated.
const CALIBRATED: f64 = 0.15;

/// `features.csv`: `index,name,weight` of the active features (weights on z-scores).
pub fn features_csv(active: &[ActiveFeature]) -> Result<Vec<u8>> {
    let mut out = String::from("index,name,weight\n");
    for f in active {
        writeln!(out, "{},{},{}", f.index, f.name, f.weight)?;
    }
    Ok(out.into_bytes())
}

/// A fraction as a whole percentage, `–` when undefined.
fn pct(v: f64) -> String {
    if v.is_finite() {
        format!("{:.0}%", 100.0 * v)
    } else {
        "–".to_string()
    }
}

/// The text of `report.md`.
pub fn write_report(
    config: &ReproduceConfig,
    records: &[TrialRecord],
    fit: &FitReport,
    maps: &MapsReport,
    table: &Table2,
    summary: &Summary,
) -> String {
    let mut md = String::new();
    // Writing into a String cannot fail.
    let _ = write_body(&mut md, config, records, fit, maps, table, summary);
    md
}

fn write_body(
    md: &mut String,
    config: &ReproduceConfig,
    records: &[TrialRecord],
    fit: &FitReport,
    maps: &MapsReport,
    table: &Table2,
    summary: &Summary,
) -> std::fmt::Result {
    writeln!(
        md,
        "# afford reproduce: Montesano & Lopes (2009), section IV, in simulation\n"
    )?;
    writeln!(
        md,
        "Seed {}, {} training trials, wall time {:.1} s (collect {:.1}, fit {:.1}, maps {:.1}, \
         Table II {:.1}). The resolved configuration is \
         [config.toml](config.toml); every trial is in [trials.jsonl](trials.jsonl), the fitted \
         model in [model.json](model.json), the fit's starts in [fit.json](fit.json).\n",
        config.seed,
        records.len(),
        summary.wall_s,
        summary.step_s.collect,
        summary.step_s.fit,
        summary.step_s.maps,
        summary.step_s.table2
    )?;

    writeln!(md, "## 1. Training trials\n")?;
    writeln!(
        md,
        "Grasps at uniformly random candidate pixels (saturation above {}, stride {}), one scene \
         per trial, control noise σ = {} m; the descriptor is taken at the pixel the hand \
         actually reached.\n",
        config.candidates.threshold, config.collect.candidate_stride, config.env.noise
    )?;
    writeln!(
        md,
        "| Object | Trials | Successes | Rate | Invalid |\n|---|---:|---:|---:|---:|"
    )?;
    for object in &config.env.objects {
        let of: Vec<&TrialRecord> = records.iter().filter(|r| &r.object == object).collect();
        let s = of.iter().filter(|r| r.success).count();
        let invalid = of.iter().filter(|r| r.reason == Reason::Invalid).count();
        writeln!(
            md,
            "| {object} | {} | {s} | {} | {invalid} |",
            of.len(),
            pct(s as f64 / of.len() as f64)
        )?;
    }
    writeln!(
        md,
        "| all | {} | {} | {} | |\n",
        records.len(),
        records.iter().filter(|r| r.success).count(),
        pct(summary.train_success_rate)
    )?;

    writeln!(md, "## 2. Kernel weights\n")?;
    writeln!(
        md,
        "Leave-one-out fit on {} standardised descriptors, {} random starts. Best start {}: \
         loss {:.4}, {} iterations, **{} active features** of 151 (listed in \
         [features.csv](features.csv)). Mean pairwise Jaccard overlap of the starts' active \
         sets: **{:.2}**. Fit time {:.1} s.\n",
        fit.points,
        fit.starts.len(),
        fit.best,
        fit.loss,
        fit.iterations,
        fit.active.len(),
        fit.active_set_jaccard,
        fit.wall_s
    )?;
    writeln!(
        md,
        "| Start | Loss | Iterations | Stop | Active |\n|---:|---:|---:|---|---:|"
    )?;
    for (i, s) in fit.starts.iter().enumerate() {
        writeln!(
            md,
            "| {i} | {:.4} | {} | {:?} | {} |",
            s.loss,
            s.iterations,
            s.stop,
            s.active.len()
        )?;
    }
    writeln!(md, "\n| Feature | Weight |\n|---|---:|")?;
    for f in &fit.active {
        writeln!(md, "| {} (#{}) | {:.4} |", f.name, f.index, f.weight)?;
    }
    writeln!(md)?;

    writeln!(md, "## 3. Maps of training scenes (Fig. 7)\n")?;
    writeln!(
        md,
        "Each row: predicted p (colour bar), posterior variance, pixels with p > 0.5 over the \
         saturation channel with the object's training trials (+ success, x failure), and the \
         Monte-Carlo ground truth on object pixels of a stride-{} grid ({} grasps a pixel), \
         which the paper could not have. Every training trial is its own scene here, so each \
         trial's grasped surface point is carried into the pictured scene through the object's \
         pose and marked where that scene's depth shows it (points on faces hidden by another \
         resting pose drop out).\n",
        config.maps.truth_stride, config.maps.truth_samples
    )?;
    for (object, file) in &maps.files {
        writeln!(md, "![{object}]({file})\n")?;
    }
    writeln!(
        md,
        "| Object | Trial | Outcome | Marked trials | Truth pixels | Mean predicted p | Mean true p | Mean abs. error | Correlation |\n\
         |---|---:|---|---:|---:|---:|---:|---:|---:|"
    )?;
    for m in &maps.images {
        writeln!(
            md,
            "| {} | {} | {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} |",
            m.object,
            m.trial.map_or("–".to_string(), |t| t.to_string()),
            m.trial_success
                .map_or("–", |s| if s { "success" } else { "failure" }),
            m.marked_trials,
            m.truth_pixels,
            m.predicted_mean,
            m.truth_mean,
            m.mean_abs_error,
            m.correlation
        )?;
    }
    writeln!(md)?;

    writeln!(md, "## 4. Novel objects (Table II, Fig. 8)\n")?;
    writeln!(
        md,
        "On each test object, {} scenes grasped once at the candidate of highest predicted p \
         averaged over the control noise (the paper's asterisk). *Predicted* is that \
         noise-aware p, *Truth* the Monte-Carlo success probability at the chosen points ({} \
         grasps each), and the last column the success rate of the same protocol over {} \
         scenes (the first {} are the ones of *Observed*). Fractions in \
         [table2.csv](table2.csv), every grasp in [table2_grasps.csv](table2_grasps.csv).\n",
        config.table2.grasps,
        config.table2.truth_samples,
        config.table2.repeats,
        config.table2.grasps
    )?;
    md.push_str(&to_markdown(
        &table.rows,
        &format!("{} scenes", config.table2.repeats),
    ));
    writeln!(md)?;
    for (object, file) in &table.files {
        writeln!(md, "![{object}]({file})\n")?;
    }
    writeln!(
        md,
        "Triangle: the candidate of maximum predicted p; asterisk: the best candidate taking the \
         control error into account (the one grasped).\n"
    )?;

    write_reading(md, config, fit, maps, table)
}

/// The honest reading: the computed numbers next to the paper's, and why they differ.
fn write_reading(
    md: &mut String,
    config: &ReproduceConfig,
    fit: &FitReport,
    maps: &MapsReport,
    table: &Table2,
) -> std::fmt::Result {
    writeln!(md, "## 5. Reading\n")?;
    let active = fit.active.len();
    let (sparsity, reason) = if active.abs_diff(PAPER_ACTIVE) <= 4 {
        ("close to", "")
    } else if active < PAPER_ACTIVE {
        (
            "fewer than",
            ", plausibly because the simulated objects are flat-coloured, so the saturation \
             channel offers less texture to choose from",
        )
    } else {
        ("more than", "")
    };
    writeln!(
        md,
        "- **Feature selection.** The fit kept {active} of 151 features, {sparsity} the paper's \
         \"in average 12\"{reason}; the best start took {} iterations (the paper: \"around one \
         hundred\"). The starts' active sets overlap with a mean Jaccard index of {:.2} ({}), \
         against the paper's \"the set of filters was stable with small variations\".",
        fit.iterations,
        fit.active_set_jaccard,
        if fit.active_set_jaccard >= 0.7 {
            "stable"
        } else if fit.active_set_jaccard >= 0.4 {
            "partly stable: the starts agree on a core and differ at the edges"
        } else {
            "not stable: different starts keep different features, so the selected set should \
             not be read as the unique relevant one"
        }
    )?;
    let correlation = mean(maps.images.iter().map(|m| m.correlation));
    let map_error = mean(maps.images.iter().map(|m| m.mean_abs_error));
    writeln!(
        md,
        "- **Maps.** Over the drawn training scenes, predicted and true p correlate at \
         {correlation:.2} on average across object pixels (mean absolute error {map_error:.2}; \
         per scene in the table of section 3). The paper could only judge its maps by their consistency across images \
         of the same object; here they can be checked against the truth directly."
    )?;

    let rows = &table.rows;
    let ours_pred = mean(rows.iter().map(|r| r.predicted));
    let ours_obs = mean(rows.iter().map(|r| r.observed));
    let ours_long = mean(rows.iter().map(|r| r.observed_100));
    let ours_truth = mean(rows.iter().map(|r| r.truth));
    let paper_pred = mean(rows.iter().filter_map(|r| r.paper_predicted));
    let paper_obs = mean(rows.iter().filter_map(|r| r.paper_observed));
    writeln!(
        md,
        "- **Table II, overall.** Mean predicted p {} (paper {}), observed {} over {} grasps \
         an object (paper {}), {} over {} scenes; the true p at the chosen points averages {}. \
         {}",
        pct(ours_pred),
        pct(paper_pred),
        pct(ours_obs),
        config.table2.grasps,
        pct(paper_obs),
        pct(ours_long),
        config.table2.repeats,
        pct(ours_truth),
        if (ours_pred - ours_truth).abs() <= CALIBRATED {
            "On average the predictions match the truth at the chosen points."
        } else if ours_pred > ours_truth {
            "On average the predictions exceed the truth at the chosen points."
        } else {
            "On average the truth at the chosen points exceeds the predictions."
        }
    )?;
    let calibration = |keep: fn(f64) -> bool| {
        let names: Vec<String> = rows
            .iter()
            .filter(|r| keep(r.predicted - r.truth))
            .map(|r| {
                format!(
                    "{} ({} predicted, {} true)",
                    paper_row(&r.object).map_or(r.object.as_str(), |p| p.label),
                    pct(r.predicted),
                    pct(r.truth)
                )
            })
            .collect();
        if names.is_empty() {
            "none".to_string()
        } else {
            names.join(", ")
        }
    };
    writeln!(
        md,
        "- **Calibration per object.** Over-confident (prediction above the truth by more than \
         {}): {}. Cautious (below it by more than {}): {}. A prediction near 50% \
         with a high posterior variance (see `plain_var` in table2_grasps.csv) is the prior \
         showing through: the chosen point lies far from the training descriptors, which the \
         paper reads as \"an indicator of an object whose features are \
         far from any point in the database\" (its basket, 50%).",
        pct(CALIBRATED),
        calibration(|gap| gap > CALIBRATED),
        pct(CALIBRATED),
        calibration(|gap| gap < -CALIBRATED)
    )?;
    let noisy5 = mean(rows.iter().map(|r| (r.observed - r.observed_100).abs()));
    writeln!(
        md,
        "- **Few grasps are noisy.** The {g}-grasp rate differs from the {}-scene rate by {} on \
         average (one grasp of {g} moves it by {:.0} points), which is the paper's own caution \
         that comparing predicted and observed on 5 trials \"is not a good indicator\".",
        config.table2.repeats,
        pct(noisy5),
        100.0 / config.table2.grasps as f64,
        g = config.table2.grasps
    )?;
    let fails = |obs: f64| obs < 0.5;
    let mut agree = Vec::new();
    let mut differ = Vec::new();
    for row in rows {
        let Some(paper) = paper_row(&row.object) else {
            continue;
        };
        let text = format!(
            "{} (ours {} over {} scenes, paper {})",
            paper.label,
            pct(row.observed_100),
            config.table2.repeats,
            pct(paper.observed)
        );
        if fails(row.observed_100) == fails(paper.observed) {
            agree.push(text);
        } else {
            differ.push(text);
        }
    }
    writeln!(
        md,
        "- **Per object.** Counting an object as graspable when at least half its grasps \
         succeed, the simulation agrees with the paper on {} of {}: {}. It differs on: {}.",
        agree.len(),
        agree.len() + differ.len(),
        if agree.is_empty() {
            "none".to_string()
        } else {
            agree.join(", ")
        },
        if differ.is_empty() {
            "none".to_string()
        } else {
            differ.join(", ")
        }
    )?;
    writeln!(
        md,
        "- **Why it differs.** The simulated hand is a two-finger top-down gripper, not \
         Baltazar's four-degree-of-freedom anthropomorphic hand, so what fits between its \
         fingers (object width against the opening, height, friction) decides success; the \
         objects are rigid primitives and hulls, so nothing deforms as the paper's basket and \
         cup may have; and the descriptors see only the saturation channel, so, as the paper \
         says of the salt shaker, they cannot tell material or slipperiness. The paper's test \
         objects are rebuilt from its photographs only, so the per-object numbers compare \
         worlds, not implementations; the protocol, the model and the noise-aware choice are \
         the same."
    )?;
    writeln!(
        md,
        "\nThe paper's Table II for reference: {}.",
        PAPER_TABLE2
            .iter()
            .map(|p| format!("{} {}/{}", p.label, pct(p.predicted), pct(p.observed)))
            .collect::<Vec<_>>()
            .join(", ")
    )
}
