//! Argument parsing and dispatch of every `afford` subcommand, and the exit-code policy.

use clap::{Parser, Subcommand};
use std::ffi::OsString;

use crate::cmd;

/// afford: learn where objects can be grasped from your own grasp attempts.
#[derive(Parser, Debug)]
#[command(name = "afford", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// The smoothed Beta learner on CSV data: predict, leave-one-out loss, bandwidth fit.
    Learner(cmd::learner::Args),
    /// Fit a model to a grasp log of your own: images, pixels, outcomes.
    Learn(cmd::learner::LearnArgs),
    /// The paper's Fig. 3: a sinusoidal success probability learned from Bernoulli trials.
    Sinus(cmd::sinus::Args),
    /// The 151-filter bank: list, response maps, descriptors at pixels, pictures.
    Features(cmd::features::Args),
    /// The object catalogue.
    Objects(cmd::objects::Args),
    /// Render a scene: RGB, depth, mask, camera.
    Render(cmd::render::Args),
    /// Run one grasp trial at a pixel.
    Grasp(cmd::grasp::Args),
    /// Monte-Carlo ground-truth success probability at a pixel or over an image.
    Truth(cmd::truth::Args),
    /// Explore: one agent, one strategy, grasping and learning.
    Explore(cmd::explore::Args),
    /// Ask/tell exploration in a world of your own: new, ask (an image in, a grasp out), tell.
    Session(cmd::session::Args),
    /// The main job: compare acquisition strategies across seeds, with learning curves.
    Compare(cmd::compare::Args),
    /// A comparison's batteries as NumPy and CSV files, to score a learner of your own on.
    Battery(cmd::battery::Args),
    /// A model's metrics on every battery of a comparison's configuration, as JSON.
    Eval(cmd::eval::Args),
    /// Rebuild aggregates, tables and plots from one or more comparison folders.
    Report(cmd::report::Args),
    /// The paper's experiment end to end.
    Reproduce(cmd::reproduce::Args),
    /// Probability and variance maps of an image under a fitted model.
    Map(cmd::map::Args),
    /// Benchmarks of every part.
    Bench(cmd::bench::Args),
}

/// Parses `args`, runs the subcommand and returns the process exit code: 0 on success (or when
/// the reader of standard output closed it early), 2 on bad input or any other failure, after
/// one line on standard error.
pub fn run<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let result = match cli.command {
        Command::Learner(a) => cmd::learner::run(a),
        Command::Learn(a) => cmd::learner::learn(a),
        Command::Sinus(a) => cmd::sinus::run(a),
        Command::Features(a) => cmd::features::run(a),
        Command::Objects(a) => cmd::objects::run(a),
        Command::Render(a) => cmd::render::run(a),
        Command::Grasp(a) => cmd::grasp::run(a),
        Command::Truth(a) => cmd::truth::run(a),
        Command::Explore(a) => cmd::explore::run(a),
        Command::Session(a) => cmd::session::run(a),
        Command::Compare(a) => cmd::compare::run(a),
        Command::Battery(a) => cmd::battery::run(a),
        Command::Eval(a) => cmd::eval::run(a),
        Command::Report(a) => cmd::report::run(a),
        Command::Reproduce(a) => cmd::reproduce::run(a),
        Command::Map(a) => cmd::map::run(a),
        Command::Bench(a) => cmd::bench::run(a),
    };
    match result {
        Ok(()) => 0,
        // The reader of standard output has gone (`afford objects | head -1`): nothing is
        // wrong, so end quietly as ripgrep does.
        Err(e) if is_broken_pipe(&e) => 0,
        Err(e) => {
            #[allow(clippy::print_stderr)]
            {
                eprintln!("afford: error: {e:#}");
            }
            2
        }
    }
}

/// Whether `error` comes from writing into a pipe whose reader has closed it.
fn is_broken_pipe(error: &anyhow::Error) -> bool {
    error.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}
