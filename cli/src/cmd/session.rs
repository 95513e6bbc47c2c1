//! `afford session new | ask | tell`: an ask/tell session for a world afford does not own (a
//! robot, another simulator), one process per step. Parsing and printing only: the session is
//! [`crate::session::Session`].

use anyhow::{Result, bail};
use serde::Serialize;
use std::path::PathBuf;

use afford_experiments::io::print_json;
use afford_experiments::session::{Session, images, parse_reason};

use crate::args::ExploreFlags;

/// Arguments of `afford session`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    step: Step,
}

#[derive(clap::Subcommand, Debug)]
enum Step {
    /// Start a session in a new folder with the options of `afford explore`.
    New(NewArgs),
    /// Show an image and get the grasp to make, as one JSON object (u, v, yaw, mean, var).
    Ask(AskArgs),
    /// Report the outcome of the grasp last asked for.
    Tell(TellArgs),
}

#[derive(clap::Args, Debug)]
struct NewArgs {
    /// The session folder (must not hold a run).
    #[arg(long)]
    out: PathBuf,
    /// The session's options, as `afford explore` takes them (the seed: the seed tree of
    /// every decision and fit; the model is finished after the last trial).
    #[command(flatten)]
    options: ExploreFlags,
}

#[derive(clap::Args, Debug)]
struct AskArgs {
    /// The session folder.
    #[arg(long)]
    out: PathBuf,
    /// The camera image (PNG or any format the `image` crate reads, as 8-bit RGB); every image
    /// of a session has the size of its first.
    #[arg(long)]
    image: PathBuf,
    /// The image's depth along the optical axis (float32 .npy, shape (H, W)), with --camera.
    #[arg(long, value_name = "D.npy")]
    depth: Option<PathBuf>,
    /// The camera of the image (JSON, as `afford render --camera` writes), with --depth.
    #[arg(long, value_name = "C.json")]
    camera: Option<PathBuf>,
    /// The object mask (an image of the same size; not 0 is object), for `use_mask`.
    #[arg(long)]
    mask: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
struct TellArgs {
    /// The session folder.
    #[arg(long)]
    out: PathBuf,
    /// 1 if the grasp lifted and held the object, 0 otherwise.
    #[arg(long, allow_hyphen_values = true)]
    success: String,
    /// Why: success, missed, slipped, blocked or invalid (an invalid trial is logged and not
    /// learned from); default success for 1, missed for 0.
    #[arg(long)]
    reason: Option<String>,
}

/// What `afford session new` prints.
#[derive(Serialize)]
struct Created {
    dir: PathBuf,
    strategy: String,
    seed: u64,
    trials: usize,
}

/// What `afford session tell` prints.
#[derive(Serialize)]
struct Told {
    trial: usize,
    success: bool,
    told: usize,
    done: bool,
}

/// Runs `afford session`.
pub fn run(args: Args) -> Result<()> {
    match args.step {
        Step::New(a) => new(a),
        Step::Ask(a) => ask(a),
        Step::Tell(a) => tell(a),
    }
}

fn new(args: NewArgs) -> Result<()> {
    let config = args.options.options().resolve()?;
    let session = Session::create(&args.out, &config)?;
    print_json(&Created {
        dir: session.dir().to_path_buf(),
        strategy: config.strategy.name().to_string(),
        seed: config.seed,
        trials: config.trials,
    })
}

fn ask(args: AskArgs) -> Result<()> {
    let image = images::from_files(
        &args.image,
        args.depth.as_deref(),
        args.camera.as_deref(),
        args.mask.as_deref(),
    )?;
    let mut session = Session::open(&args.out)?;
    let (asked, _) = session.ask(image)?;
    print_json(&asked)
}

fn tell(args: TellArgs) -> Result<()> {
    let success = match args.success.as_str() {
        "1" => true,
        "0" => false,
        other => bail!("--success {other}: must be 1 (held) or 0 (not held)"),
    };
    let reason = args.reason.as_deref().map(parse_reason).transpose()?;
    let mut session = Session::open(&args.out)?;
    let record = session.tell(success, reason)?;
    print_json(&Told {
        trial: record.trial,
        success: record.success,
        told: session.trials().len(),
        done: session.is_done(),
    })
}
