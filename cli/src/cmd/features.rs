//! `afford features`: the 151-filter bank on the command line (list, maps, descriptors, pictures),
//! on the saturation and depth channels of the agent's perception.

use afford_agent::{DepthImage, FeatureParams, Perception};
use afford_learner::features::{FilterBank, feature_names};
use anyhow::{Context, Result, bail};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use afford_experiments::figures::features::{kernel_grid, map_grid};
use afford_experiments::io::write_atomic;

/// Arguments of `afford features`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print the bank as CSV on standard output: index,name,width,height (kernel size in px).
    #[arg(long)]
    list: bool,
    /// Input image (PNG; grey or RGBA is converted to RGB).
    #[arg(long, value_name = "IN.png")]
    image: Option<PathBuf>,
    /// Pixels to describe (CSV with header `u,v`); with --out, writes descriptors as CSV.
    #[arg(long, value_name = "P.csv")]
    pixels: Option<PathBuf>,
    /// Output: the response maps as .npy (float32, shape (151·channels, H, W)), or with
    /// --pixels the descriptors as CSV (header u,v,<names>).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// The channels the bank runs on, comma-separated, in descriptor order: `saturation` (HSV
    /// saturation) and `depth` (height above the table, metres; needs --depth and --camera).
    /// Names are `<channel>/<filter>` unless the channel is saturation alone.
    #[arg(long, default_value = "saturation", value_name = "LIST")]
    channels: String,
    /// The image's depth along the optical axis (float32 .npy, shape (H, W), as `afford render
    /// --depth` writes); read for the depth channel only.
    #[arg(long, value_name = "D.npy")]
    depth: Option<PathBuf>,
    /// The camera of the image (JSON, as `afford render --camera` writes), which turns depth
    /// into height; read for the depth channel only.
    #[arg(long, value_name = "C.json")]
    camera: Option<PathBuf>,
    /// Draw the bank's kernels as a labelled grid (PNG).
    #[arg(long, value_name = "OUT.png")]
    kernels: Option<PathBuf>,
    /// Draw the image's 151 response maps as a labelled grid (PNG).
    #[arg(long, value_name = "OUT.png")]
    maps: Option<PathBuf>,
    /// Image width the kernels are sized for with --list and --kernels (scales follow width):
    /// at most 8192 (the widest image the world renders) with --list, 2048 with --kernels
    /// (whose picture holds every kernel's values).
    #[arg(long, default_value_t = 160, value_name = "PX")]
    width: usize,
}

/// The largest `--width` of `--list`: the widest camera image (`camera.width`'s bound).
const MAX_LIST_WIDTH: usize = 8192;
/// The largest `--width` of `--kernels`: the kernels grow with the square of the width, and
/// at 2048 pixels the picture's values take about half a gigabyte.
const MAX_KERNELS_WIDTH: usize = 2048;

/// Refuses a `--width` above `max` (`what`: the option it is used with), before any work.
fn check_width(width: usize, max: usize, what: &str) -> Result<()> {
    if width > max {
        bail!("--width {width}: must be at most {max} pixels with {what}");
    }
    Ok(())
}

/// Runs `afford features`.
pub fn run(args: Args) -> Result<()> {
    if args.list {
        check_width(args.width, MAX_LIST_WIDTH, "--list")?;
        return list(args.width);
    }
    if let Some(path) = &args.kernels {
        check_width(args.width, MAX_KERNELS_WIDTH, "--kernels")?;
        return write_atomic(path, &kernel_grid(args.width)?);
    }
    let Some(image_path) = &args.image else {
        bail!(
            "afford features: give --list, --kernels OUT.png, or --image IN.png with --out or --maps"
        );
    };
    if args.out.is_none() && args.maps.is_none() {
        bail!("afford features: --image needs --out FILE or --maps OUT.png");
    }
    if args.pixels.is_some() && args.out.is_none() {
        bail!("afford features: --pixels needs --out F.csv");
    }
    let features = FeatureParams::from_list(&args.channels).context("--channels")?;
    let (rgb, width, height) = load_rgb(image_path)?;
    let perception = Perception::new(width as u32, height as u32, &features)
        .with_context(|| format!("{}", image_path.display()))?;
    let depth = afford_experiments::io::depth_input::for_channels(
        &features,
        args.depth.as_deref(),
        args.camera.as_deref(),
        (width, height),
        "--channels",
    )?;
    let depth_image = depth
        .as_ref()
        .map(|(depth, camera)| DepthImage { depth, camera });
    let view = perception.look_at(&rgb, depth_image)?;
    let names = perception.feature_names();
    let pixels = match &args.pixels {
        Some(path) => Some(read_pixels(path, width, height)?),
        None => None,
    };
    // Everything is validated; compute, then write.
    let maps = if pixels.is_none() || args.maps.is_some() {
        Some(perception.response_maps(&view)?)
    } else {
        None
    };
    if let (Some(out), Some(pixels)) = (&args.out, &pixels) {
        let all: Vec<usize> = (0..names.len()).collect();
        let values = perception.describe(&view, pixels, &all)?;
        write_atomic(out, descriptor_csv(&names, pixels, &values).as_bytes())?;
    } else if let (Some(out), Some(maps)) = (&args.out, &maps) {
        afford_experiments::io::npy::write(out, &[names.len(), height, width], maps)?;
    }
    if let (Some(path), Some(maps)) = (&args.maps, &maps) {
        write_atomic(path, &map_grid(&names, maps, width, height)?)?;
    }
    Ok(())
}

fn list(width: usize) -> Result<()> {
    let bank = FilterBank::new(width, 1).context("--width")?;
    let mut text = String::from("index,name,width,height\n");
    for (index, name) in feature_names().iter().enumerate() {
        let (kw, kh, _) = bank.kernel_2d(index)?;
        writeln!(text, "{index},{name},{kw},{kh}")?;
    }
    afford_experiments::io::print_text(&text)
}

/// Decodes a PNG into RGB bytes, width and height.
fn load_rgb(path: &Path) -> Result<(Vec<u8>, usize, usize)> {
    let bytes = std::fs::read(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let image = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png)
        .map_err(|e| anyhow::anyhow!("{}: not a readable PNG: {e}", path.display()))?
        .to_rgb8();
    let (w, h) = (image.width() as usize, image.height() as usize);
    Ok((image.into_raw(), w, h))
}

/// Reads a pixels file: header `u,v`, then one integer pixel per line, inside the image.
fn read_pixels(path: &Path, width: usize, height: usize) -> Result<Vec<[u32; 2]>> {
    let name = path.display();
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .with_context(|| format!("{name}: cannot read"))?;
    let header = reader
        .headers()
        .with_context(|| format!("{name}:1: cannot read the header"))?;
    if header.iter().collect::<Vec<_>>() != ["u", "v"] {
        bail!("{name}:1: the header must be `u,v`");
    }
    let mut pixels = Vec::new();
    for record in reader.records() {
        let record = record.with_context(|| format!("{name}: malformed CSV"))?;
        let line = record.position().map_or(0, |p| p.line());
        let coordinate = |i: usize, axis: &str| -> Result<u32> {
            let field = record.get(i).unwrap_or("");
            field.parse().with_context(|| {
                format!("{name}:{line}: {axis} = '{field}' is not a non-negative integer")
            })
        };
        let (u, v) = (coordinate(0, "u")?, coordinate(1, "v")?);
        if u as usize >= width || v as usize >= height {
            bail!("{name}:{line}: pixel [{u}, {v}] is outside the {width}x{height} image");
        }
        pixels.push([u, v]);
    }
    Ok(pixels)
}

/// The descriptors as CSV: header `u,v,<names>`, numbers in shortest round-trip form.
fn descriptor_csv(names: &[String], pixels: &[[u32; 2]], values: &[f64]) -> String {
    let mut text = format!("u,v,{}\n", names.join(","));
    for (pixel, row) in pixels.iter().zip(values.chunks_exact(names.len())) {
        let _ = write!(text, "{},{}", pixel[0], pixel[1]);
        for v in row {
            let _ = write!(text, ",{v}");
        }
        text.push('\n');
    }
    text
}
