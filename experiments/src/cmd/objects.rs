//! `afford objects`: the object catalogue, as a table or as JSON.

use std::io::Write;

use afford_env::catalogue;
use anyhow::Result;

/// Arguments of `afford objects`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print a JSON array of the objects (name, set, size, mass, friction, material, parts,
    /// rests) instead of a table.
    #[arg(long)]
    json: bool,
}

/// Runs `afford objects`.
pub fn run(args: Args) -> Result<()> {
    if args.json {
        return crate::io::print_json(&catalogue()?);
    }
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "| name | set | size (m) | mass (kg) | friction | material | poses |"
    )?;
    writeln!(out, "|---|---|---|---:|---:|---|---|")?;
    for o in catalogue()? {
        let set = serde_json::to_value(o.set)?;
        // Each pose with its share of the resets (for dropped rests, of the drops).
        let total: f64 = o.rests.iter().map(|r| r.weight).sum();
        let rests: Vec<String> = o
            .rests
            .iter()
            .map(|r| format!("{} ({:.0} %)", r.name, 100.0 * r.weight / total))
            .collect();
        writeln!(
            out,
            "| {} | {} | {} x {} x {} | {} | {} | {} | {} |",
            o.name,
            set.as_str().unwrap_or(""),
            o.size[0],
            o.size[1],
            o.size[2],
            o.mass,
            o.friction,
            o.material,
            rests.join(", ")
        )?;
    }
    Ok(())
}
