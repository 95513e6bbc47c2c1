//! `afford bench`: runs the benchmark sections and prints a table or one JSON object.

use anyhow::{Result, bail};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;

use afford_experiments::bench::{Figure, SECTIONS};

/// Arguments of `afford bench`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print one JSON object `{key: value}` instead of a table.
    #[arg(long)]
    json: bool,
    /// Run only this section (env, features, learner, agent, session, reproduce; learner-large, the
    /// longest, runs only when named here).
    #[arg(long, value_name = "SECTION")]
    only: Option<String>,
}

/// Runs `afford bench`.
pub fn run(args: Args) -> Result<()> {
    let sections: Vec<_> = match &args.only {
        Some(name) => {
            let found: Vec<_> = SECTIONS.iter().filter(|s| s.name == name).collect();
            if found.is_empty() {
                let names: Vec<_> = SECTIONS.iter().map(|s| s.name).collect();
                bail!(
                    "unknown bench section '{name}'; known: {}",
                    names.join(", ")
                );
            }
            found
        }
        None => SECTIONS.iter().filter(|s| s.by_default).collect(),
    };
    let _ = writeln!(std::io::stderr(), "bench: on {}", machine());
    let mut figures: Vec<Figure> = Vec::new();
    for section in sections {
        let mut err = std::io::stderr().lock();
        let _ = writeln!(err, "bench: {} ...", section.name);
        drop(err);
        figures.extend((section.run)()?);
    }
    let mut out = String::new();
    if args.json {
        let map: BTreeMap<&str, f64> = figures.iter().map(|f| (f.key.as_str(), f.value)).collect();
        writeln!(out, "{}", serde_json::to_string(&map)?)?;
    } else {
        writeln!(out, "| figure | value | unit | target |")?;
        writeln!(out, "|---|---:|---|---|")?;
        for f in &figures {
            writeln!(
                out,
                "| {} | {} | {} | {} |",
                f.key,
                format_value(f.value),
                f.unit,
                f.target.unwrap_or("")
            )?;
        }
    }
    afford_experiments::io::print_text(&out)
}

/// The CPU, the threads the parallel parts use and the learner's vector path, which the
/// figures depend on: `Intel(R) Xeon(R) ..., 2 threads, avx512 vectors`.
fn machine() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|info| {
            let line = info.lines().find(|l| l.starts_with("model name"))?;
            Some(line.split_once(':')?.1.trim().to_string())
        })
        .unwrap_or_else(|| "an unnamed CPU".to_string());
    format!(
        "{model}, {} threads, {} vectors",
        rayon::current_num_threads(),
        afford_learner::vector_path()
    )
}

/// Integers as integers, other values with at least five significant digits up to 1000 (a
/// loss of 357.79 stays distinguishable from another fit's).
fn format_value(v: f64) -> String {
    if v.abs() >= 1000.0 || v == v.trunc() {
        format!("{v:.0}")
    } else if v.abs() >= 100.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

#[cfg(test)]
mod tests {
    use super::format_value;

    #[test]
    fn values_keep_their_significant_digits() {
        assert_eq!(format_value(357.792_768), "357.79");
        assert_eq!(format_value(4252.8), "4253");
        assert_eq!(format_value(23.537_1), "23.537");
        assert_eq!(format_value(6.0), "6");
    }
}
