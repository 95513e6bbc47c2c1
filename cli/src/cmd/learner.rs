//! `afford learner`: the learners on CSV files: predict, leave-one-out (smoothed Beta), fit.

use afford_agent::FeatureParams;
use afford_learner::{
    BayesLogisticParams, DEFAULT_LOO_SAMPLE, Dataset, FitParams, LOO_SAMPLE_ABOVE, LooSample,
    LooSampleUsed, ModelKind, Prior, PriorPrecision, SmoothedBeta, Stop, loo_loss_grad,
};
use anyhow::{Result, bail};
use clap::Subcommand;
use serde::Serialize;
use std::path::{Path, PathBuf};

use afford_experiments::grasp_log;
use afford_experiments::io::learner_csv::{
    parse_prior, predictions_csv, read_groups, read_queries, read_training, read_weights,
};
use afford_experiments::io::{print_json, read_model, write_atomic, write_json_atomic};

/// Arguments of `afford learner`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    command: LearnerCommand,
}

#[derive(Subcommand, Debug)]
enum LearnerCommand {
    /// Posteriors at query points, from training data and weights or from a fitted model.
    Predict(PredictArgs),
    /// The leave-one-out loss and its gradient at given weights (one JSON object).
    Loo(LooArgs),
    /// Choose the weights by minimising the leave-one-out loss; write the model.
    Fit(FitArgs),
}

/// `afford learner predict`.
#[derive(clap::Args, Debug)]
struct PredictArgs {
    /// Training CSV `x0,…,x{d-1},successes,failures` (with --weights).
    #[arg(
        long,
        value_name = "T.csv",
        requires = "weights",
        conflicts_with = "model"
    )]
    train: Option<PathBuf>,
    /// Weights CSV: one row of d numbers ≥ 0 (header optional).
    #[arg(
        long,
        value_name = "W.csv",
        requires = "train",
        conflicts_with = "model"
    )]
    weights: Option<PathBuf>,
    /// A fitted model of either family (from `afford learner fit`, or a run's model.json).
    #[arg(long, value_name = "M.json", required_unless_present = "train")]
    model: Option<PathBuf>,
    /// Query CSV `x0,…,x{d-1}`.
    #[arg(long, value_name = "Q.csv")]
    query: PathBuf,
    /// Prior Beta(A, B), both > 0 (default 1,1; not with --model, which holds its prior).
    #[arg(long, value_name = "A,B", conflicts_with = "model")]
    prior: Option<String>,
    /// Output CSV `alpha,beta,mean,var`.
    #[arg(long, value_name = "P.csv")]
    out: PathBuf,
}

/// `afford learner loo`.
#[derive(clap::Args, Debug)]
struct LooArgs {
    /// Training CSV `x0,…,x{d-1},successes,failures`.
    #[arg(long, value_name = "T.csv")]
    train: PathBuf,
    /// Weights CSV: one row of d numbers ≥ 0 (header optional).
    #[arg(long, value_name = "W.csv")]
    weights: PathBuf,
    /// Prior Beta(A, B), both > 0.
    #[arg(long, value_name = "A,B", default_value = "1,1")]
    prior: String,
}

/// `afford learner fit`.
#[derive(clap::Args, Debug)]
struct FitArgs {
    /// Training CSV `x0,…,x{d-1},successes,failures`.
    #[arg(long, value_name = "T.csv")]
    train: PathBuf,
    #[command(flatten)]
    fit: FitFlags,
    /// Leave one group out: a CSV with the header `group` and one label per training row (any
    /// text, e.g. the object of each trial); each point is then predicted from the points of
    /// the other groups only.
    #[arg(long, value_name = "G.csv")]
    groups: Option<PathBuf>,
    /// Output model JSON.
    #[arg(long, value_name = "M.json")]
    out: PathBuf,
}

/// Arguments of `afford learn`: a model fitted to a grasp log of your own.
#[derive(clap::Args, Debug)]
pub struct LearnArgs {
    /// The grasp log: a CSV with the header `image,u,v[,yaw],success[,depth,camera]`, one
    /// grasp per row (the pixel reached, the yaw in radians, 1 or 0; depth `.npy` and camera
    /// JSON where the channels or a turned hand need them).
    #[arg(long, value_name = "grasps.csv")]
    log: PathBuf,
    /// The folder the log's file names are relative to.
    #[arg(long, value_name = "DIR")]
    images: PathBuf,
    /// The descriptor channels, comma-separated (default saturation; `saturation,depth`).
    #[arg(long, default_value = "saturation")]
    channels: String,
    #[command(flatten)]
    fit: FitFlags,
    /// Output model JSON (records the channels, for `afford map` and sessions).
    #[arg(long, value_name = "M.json")]
    out: PathBuf,
}

/// The fit's options, shared by `afford learner fit` and `afford learn`.
#[derive(clap::Args, Debug)]
struct FitFlags {
    /// The model family: smoothed-beta (bandwidths by leave-one-out; the options below) or
    /// bayes-logistic (Laplace posterior; only --prior-precision applies).
    #[arg(long, value_name = "FAMILY", default_value = "smoothed-beta")]
    model: String,
    /// bayes-logistic: the prior precision of the standardised weights, a positive number, or
    /// `evidence` (the default) to choose it by the evidence.
    // Hyphen values reach `parse_precision`, so `-1` or `-inf` is refused in one line naming
    // the value rather than by clap's usage text.
    #[arg(long, value_name = "L|evidence", allow_hyphen_values = true)]
    prior_precision: Option<String>,
    /// Prior Beta(A, B), both > 0.
    #[arg(long, value_name = "A,B", default_value = "1,1")]
    prior: String,
    /// Random starts; the best loss wins.
    #[arg(long, default_value_t = 5)]
    restarts: usize,
    /// Seed of the random starts.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Z-score the features first; the model stores that and takes raw features.
    #[arg(long)]
    standardize: bool,
    /// Iteration limit per start.
    #[arg(long, default_value_t = FitParams::default().max_iter)]
    max_iter: usize,
    /// Held-out points of the leave-one-out loss: M (a seeded sample), all or 0, or auto.
    #[arg(long, value_name = "M|all|auto", default_value = "auto", long_help = loo_sample_help())]
    loo_sample: String,
}

impl FitFlags {
    /// The model family, refusing a setting of the other family.
    fn family(&self) -> Result<ModelKind> {
        let family = parse_family(&self.model)?;
        if let (ModelKind::SmoothedBeta, Some(text)) = (family, &self.prior_precision) {
            bail!(
                "--prior-precision {text}: a setting of --model bayes-logistic, not of {}",
                self.model
            );
        }
        Ok(family)
    }
}

/// The long help of `--loo-sample`, with the thresholds of the library.
fn loo_sample_help() -> String {
    format!(
        "Held-out points of the leave-one-out loss: a number M (a seeded sample; every point \
         stays in the kernel sums, so each term is exact and the scaled sum unbiased), `all` or 0 \
         (the exact loss), or `auto`: exact up to {LOO_SAMPLE_ABOVE} points with trials, \
         M = {DEFAULT_LOO_SAMPLE} above. The model file records a sample when one was used."
    )
}

/// `--loo-sample`: `auto`, `all` or 0, or a number of held-out points.
fn parse_loo_sample(text: &str) -> Result<LooSample> {
    match text {
        "auto" => Ok(LooSample::Auto),
        "all" | "0" => Ok(LooSample::All),
        _ => match text.parse() {
            Ok(points) => Ok(LooSample::Points(points)),
            Err(_) => {
                bail!("--loo-sample {text}: expected a number of held-out points, all or auto")
            }
        },
    }
}

/// Runs `afford learner`.
pub fn run(args: Args) -> Result<()> {
    match args.command {
        LearnerCommand::Predict(a) => predict(a),
        LearnerCommand::Loo(a) => loo(a),
        LearnerCommand::Fit(a) => fit(a),
    }
}

/// Builds a model from training data and weights, naming the file on an error.
fn model_from_files(train: &Path, weights: &Path, prior: Prior) -> Result<SmoothedBeta> {
    let data = read_training(train)?;
    let w = read_weights(weights, data.d)?;
    match SmoothedBeta::new(data, w, prior, None) {
        Ok(model) => Ok(model),
        Err(e) => bail!("{}: {e}", train.display()),
    }
}

fn predict(args: PredictArgs) -> Result<()> {
    let model = match (&args.model, &args.train, &args.weights) {
        (Some(path), _, _) => read_model(path)?,
        (None, Some(train), Some(weights)) => {
            let prior = parse_prior(args.prior.as_deref().unwrap_or("1,1"))?;
            model_from_files(train, weights, prior)?.into()
        }
        _ => bail!("predict needs --model, or --train with --weights"),
    };
    let queries = read_queries(&args.query, model.d())?;
    let posteriors = model.posteriors(&queries);
    write_atomic(&args.out, predictions_csv(&posteriors).as_bytes())
}

#[derive(Serialize)]
struct LooOutput {
    loss: f64,
    grad: Vec<f64>,
}

fn loo(args: LooArgs) -> Result<()> {
    let prior = parse_prior(&args.prior)?;
    let data = read_training(&args.train)?;
    let weights = read_weights(&args.weights, data.d)?;
    let (loss, grad) = match loo_loss_grad(&data, &weights, prior) {
        Ok(result) => result,
        Err(e) => bail!("{}: {e}", args.train.display()),
    };
    print_json(&LooOutput { loss, grad })
}

#[derive(Serialize)]
struct StartOutput {
    loss: f64,
    iterations: usize,
    active: Vec<usize>,
    stop: Stop,
}

#[derive(Serialize)]
struct FitOutput<'a> {
    loss: f64,
    weights: &'a [f64],
    active: &'a [usize],
    iterations: usize,
    best_start: usize,
    standardize: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    loo_sample: Option<LooSampleUsed>,
    starts: Vec<StartOutput>,
}

/// `--model`: a model family's name.
fn parse_family(text: &str) -> Result<ModelKind> {
    [ModelKind::SmoothedBeta, ModelKind::BayesLogistic]
        .into_iter()
        .find(|k| k.name() == text)
        .ok_or_else(|| {
            anyhow::anyhow!("--model {text}: not a model family (smoothed-beta, bayes-logistic)")
        })
}

/// `--prior-precision`: `evidence` or a finite positive number.
fn parse_precision(text: &str) -> Result<PriorPrecision> {
    let precision = match text {
        "evidence" => PriorPrecision::Evidence,
        _ => match text.parse::<f64>() {
            Ok(v) => PriorPrecision::Fixed(v),
            Err(_) => bail!("--prior-precision {text}: expected a positive number or evidence"),
        },
    };
    if let Err(e) = precision.check() {
        bail!("--prior-precision {text}: {e}");
    }
    Ok(precision)
}

#[derive(Serialize)]
struct LogisticFitOutput<'a> {
    model: &'static str,
    points: usize,
    prior_precision: f64,
    prior_precision_rule: &'static str,
    objective: f64,
    iterations: usize,
    active: &'a [usize],
}

fn fit(args: FitArgs) -> Result<()> {
    let family = args.fit.family()?;
    let data = read_training(&args.train)?;
    let groups = match (&args.groups, family) {
        (Some(path), ModelKind::SmoothedBeta) => Some(read_groups(path, data.n())?),
        _ => None,
    };
    fit_and_write(
        &args.fit,
        &data,
        groups.as_deref(),
        &args.train,
        &args.out,
        Vec::new(),
    )
}

/// Runs `afford learn`: the grasp log's descriptors fitted as `afford learner fit` fits a
/// training CSV.
pub fn learn(args: LearnArgs) -> Result<()> {
    let features = FeatureParams::from_list(&args.channels)
        .map_err(|e| anyhow::anyhow!("--channels {}: {e}", args.channels))?;
    args.fit.family()?;
    let data = grasp_log::read(&args.log, &args.images, &features)?;
    fit_and_write(
        &args.fit,
        &data,
        None,
        &args.log,
        &args.out,
        features.recorded(),
    )
}

/// Fits `data` (read from `source`) with `flags`, writes the model recording `channels` to
/// `out` and prints the fit's summary.
fn fit_and_write(
    flags: &FitFlags,
    data: &Dataset,
    groups: Option<&[usize]>,
    source: &Path,
    out: &Path,
    channels: Vec<String>,
) -> Result<()> {
    if flags.family()? == ModelKind::BayesLogistic {
        return fit_logistic(flags, data, source, out, channels);
    }
    let prior = parse_prior(&flags.prior)?;
    let loo_sample = parse_loo_sample(&flags.loo_sample)?;
    let params = FitParams::default()
        .prior(prior)
        .restarts(flags.restarts)
        .seed(flags.seed)
        .standardize(flags.standardize)
        .max_iter(flags.max_iter)
        .loo_sample(loo_sample);
    let fit = match groups {
        Some(groups) => params.fit_in_groups(data, None, groups),
        None => params.fit(data),
    };
    let fit = match fit {
        Ok(fit) => fit,
        Err(e) => bail!("{}: {e}", source.display()),
    };
    write_json_atomic(out, &fit.model.clone().with_channels(channels))?;
    print_json(&FitOutput {
        loss: fit.loss,
        weights: fit.model.weights(),
        active: &fit.active,
        iterations: fit.iterations,
        best_start: fit.best,
        standardize: flags.standardize,
        loo_sample: fit.loo_sample,
        starts: fit
            .starts
            .iter()
            .map(|s| StartOutput {
                loss: s.loss,
                iterations: s.iterations,
                active: s.active.clone(),
                stop: s.stop,
            })
            .collect(),
    })
}

fn fit_logistic(
    flags: &FitFlags,
    data: &Dataset,
    source: &Path,
    out: &Path,
    channels: Vec<String>,
) -> Result<()> {
    let precision = parse_precision(flags.prior_precision.as_deref().unwrap_or("evidence"))?;
    let model = match BayesLogisticParams::default()
        .prior_precision(precision)
        .fit(data)
    {
        Ok(model) => model.with_channels(channels),
        Err(e) => bail!("{}: {e}", source.display()),
    };
    write_json_atomic(out, &model)?;
    let report = model.fit_report();
    print_json(&LogisticFitOutput {
        model: ModelKind::BayesLogistic.name(),
        points: model.n(),
        prior_precision: model.prior_precision(),
        prior_precision_rule: match precision {
            PriorPrecision::Evidence => "evidence",
            PriorPrecision::Fixed(_) => "fixed",
        },
        objective: report.map_or(f64::NAN, |r| r.objective),
        iterations: report.map_or(0, |r| r.iterations),
        active: &model.active_features(),
    })
}
