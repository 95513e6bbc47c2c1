//! `afford objects`: the object catalogue in use, as a table or as JSON (itself a catalogue
//! file, which `--catalogue` reads back).

use std::fmt::Write;

use afford_env::Catalogue;
use anyhow::Result;

use crate::args::CatalogueArg;

/// Arguments of `afford objects`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print a JSON array of the objects (name, set, size, mass, friction, material, parts,
    /// rests) instead of a table; saved as a `.json` file it is a catalogue (`size` is ignored
    /// on input).
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    catalogue: CatalogueArg,
}

/// Runs `afford objects`.
pub fn run(args: Args) -> Result<()> {
    let catalogue = Catalogue::resolve(args.catalogue.catalogue.as_deref())?;
    if args.json {
        return afford_experiments::io::print_json(&catalogue.objects());
    }
    let mut out = String::new();
    writeln!(
        out,
        "| name | set | size (m) | mass (kg) | friction | material | poses |"
    )?;
    writeln!(out, "|---|---|---|---:|---:|---|---|")?;
    for o in catalogue.objects() {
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
            o.set,
            o.size[0],
            o.size[1],
            o.size[2],
            o.mass,
            o.friction,
            o.material,
            rests.join(", ")
        )?;
    }
    afford_experiments::io::print_text(&out)
}
