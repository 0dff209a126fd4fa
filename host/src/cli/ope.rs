//! `pfsm ope`: estimate a target policy's value from episodes in a JSON Lines file.

use std::fs::File;
use std::io::{BufReader, Write};
use std::path::PathBuf;

use anyhow::{Context, Result};
use serde::Serialize;

use super::named;
use crate::estimator::Estimator;
use crate::ope::jsonl::{read_episodes, EpisodeFile};
use crate::ope::{bootstrap_estimate, Estimate, Evaluation, Start, Weighting};
use crate::stats::{Bootstrap, BootstrapIntervals, Interval};

/// Estimate a target policy's value by importance sampling.
///
/// FILE holds one episode per line: {"steps":[{"s":"13-1-2","a":"hit","b":0.5,"pi":1.0,"r":0},
/// ...]} with s (state) and a (action) strings or integers, b and pi the behaviour and target
/// probabilities of the action taken, r the reward after the step. An optional "run" per line
/// groups episodes for the bootstrap.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Episodes, one JSON object per line.
    pub file: PathBuf,
    /// Importance-sampling estimator.
    #[arg(long, value_parser = named::<Estimator>(&Estimator::WEIGHTED_NAMES), default_value_t = Estimator::Wis)]
    pub estimator: Estimator,
    /// Estimate the value of this state, from each episode's first visit, instead of the start
    /// value.
    #[arg(long)]
    pub state: Option<String>,
    /// Also give bootstrap intervals from this many resamples of runs (of episodes when the
    /// file names no runs).
    #[arg(long, value_name = "RESAMPLES")]
    pub bootstrap: Option<usize>,
    /// Confidence level of the bootstrap intervals.
    #[arg(long, default_value_t = 0.95)]
    pub level: f64,
    /// Seed of the bootstrap resampling.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> Result<()> {
    let reader =
        File::open(&args.file).with_context(|| format!("cannot open {}", args.file.display()))?;
    let file = read_episodes(BufReader::new(reader))
        .with_context(|| format!("{}", args.file.display()))?;
    // A state no episode names is a state no episode visits: the estimate is undefined.
    let start = match &args.state {
        None => Start::Initial,
        Some(name) => Start::FirstVisit(file.states.id(name).unwrap_or(u32::MAX)),
    };
    let evaluation = *file.episodes.evaluate(start).get(weighting(&args)?);
    let intervals = match args.bootstrap {
        Some(resamples) => Some(bootstrap(&file, start, &args, resamples)?),
        None => None,
    };
    let mut out = std::io::stdout().lock();
    if args.json {
        let report = json_report(&args, &file, &evaluation, intervals.as_ref())?;
        writeln!(out, "{report}")?;
    } else {
        write_text(&mut out, &args, &file, &evaluation, intervals.as_ref())?;
    }
    Ok(())
}

fn bootstrap(
    file: &EpisodeFile,
    start: Start,
    args: &Args,
    resamples: usize,
) -> Result<BootstrapIntervals> {
    let config = Bootstrap {
        resamples,
        level: args.level,
        seed: args.seed,
    };
    bootstrap_estimate(
        &file.episodes,
        &file.groups(),
        start,
        weighting(args)?,
        &config,
    )
    .context("bootstrap")
}

/// How `--estimator` combines the weights (clap lets only the four importance-sampling
/// estimators through).
fn weighting(args: &Args) -> Result<Weighting> {
    args.estimator.weighting().ok_or_else(|| {
        anyhow::anyhow!(
            "--estimator {}: generic episodes take one of {}",
            args.estimator,
            Estimator::WEIGHTED_NAMES.join(", ")
        )
    })
}

fn target(args: &Args) -> String {
    match &args.state {
        None => "the start value".to_owned(),
        Some(state) => format!("state `{state}` (from its first visit)"),
    }
}

fn write_text(
    out: &mut impl Write,
    args: &Args,
    file: &EpisodeFile,
    evaluation: &Evaluation,
    intervals: Option<&BootstrapIntervals>,
) -> Result<()> {
    let d = &evaluation.diagnostics;
    match evaluation.estimate {
        Estimate::Value(v) => {
            let v = significant(v);
            writeln!(
                out,
                "{} estimate of {}: {v}",
                weighting(args)?,
                target(args)
            )?
        }
        Estimate::Undefined { reason } => writeln!(
            out,
            "{} estimate of {}: undefined ({reason})",
            weighting(args)?,
            target(args)
        )?,
    }
    writeln!(out, "episodes          {}", file.episodes.len())?;
    if args.state.is_some() {
        writeln!(out, "visiting          {}", d.episodes)?;
    }
    writeln!(out, "non-zero weight   {}", d.nonzero)?;
    writeln!(
        out,
        "effective size    {:.3} (Kish)",
        d.effective_sample_size
    )?;
    match d.max_weight_share {
        Some(share) => writeln!(out, "largest weight    {share:.6} of the total")?,
        None => writeln!(out, "largest weight    none (all weights are zero)")?,
    }
    if let Some(b) = intervals {
        let groups = if file.run_of.is_empty() {
            "episodes"
        } else {
            "runs"
        };
        writeln!(
            out,
            "bootstrap         {} resamples of {groups}, {} defined, level {}",
            b.resamples, b.defined, args.level
        )?;
        let interval =
            |i: Interval| format!("[{}, {}]", significant(i.lower), significant(i.upper));
        writeln!(out, "  percentile      {}", interval(b.percentile))?;
        match b.bca {
            Some(i) => writeln!(out, "  BCa             {}", interval(i))?,
            None => writeln!(
                out,
                "  BCa             undefined (estimate outside the resamples)"
            )?,
        }
    }
    Ok(())
}

/// Six significant digits, in plain notation where that stays short (JSON keeps every digit).
fn significant(v: f64) -> String {
    let magnitude = v.abs();
    if v == 0.0 || (1e-4..1e6).contains(&magnitude) {
        let decimals = (5 - magnitude.log10().floor() as i32).max(0) as usize;
        let text = format!("{v:.decimals$}");
        let text = if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.')
        } else {
            &text
        };
        text.to_owned()
    } else {
        format!("{v:.5e}")
    }
}

/// `pfsm ope --json`: the estimate, its weights' diagnostics and the bootstrap intervals.
#[derive(Debug, Serialize)]
pub struct OpeReport {
    /// `ois`, `wis`, `pdis` or `cwpdis`.
    pub estimator: &'static str,
    /// The state whose first-visit value is estimated; `null` for the start value.
    pub state: Option<String>,
    /// The estimate; `null` when undefined.
    pub estimate: Option<f64>,
    /// Why the estimate is undefined; `null` when defined.
    pub undefined: Option<String>,
    /// Episodes read.
    pub episodes: usize,
    /// Episodes used (for a state: those visiting it).
    pub visiting: usize,
    pub nonzero_weights: usize,
    /// Kish effective sample size.
    pub effective_sample_size: f64,
    /// Largest weight share; `null` when every weight is 0.
    pub max_weight_share: Option<f64>,
    /// Absent without `--bootstrap`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bootstrap: Option<BootstrapReport>,
}

/// The bootstrap intervals of `pfsm ope --bootstrap N`.
#[derive(Debug, Serialize)]
pub struct BootstrapReport {
    pub resamples: usize,
    /// Resamples on which the estimate was defined.
    pub defined: usize,
    pub level: f64,
    /// What was resampled: `runs` when the episodes name their runs, else `episodes`.
    pub groups: &'static str,
    pub percentile: IntervalReport,
    /// `null` when BCa is undefined.
    pub bca: Option<IntervalReport>,
}

/// An interval.
#[derive(Debug, Serialize)]
pub struct IntervalReport {
    pub lower: f64,
    pub upper: f64,
}

impl From<Interval> for IntervalReport {
    fn from(i: Interval) -> IntervalReport {
        IntervalReport {
            lower: i.lower,
            upper: i.upper,
        }
    }
}

fn json_report(
    args: &Args,
    file: &EpisodeFile,
    evaluation: &Evaluation,
    intervals: Option<&BootstrapIntervals>,
) -> Result<String> {
    let d = &evaluation.diagnostics;
    let (estimate, undefined) = match evaluation.estimate {
        Estimate::Value(v) => (Some(v), None),
        Estimate::Undefined { reason } => (None, Some(reason.to_string())),
    };
    let report = OpeReport {
        estimator: args.estimator.name(),
        state: args.state.clone(),
        estimate,
        undefined,
        episodes: file.episodes.len(),
        visiting: d.episodes,
        nonzero_weights: d.nonzero,
        effective_sample_size: d.effective_sample_size,
        max_weight_share: d.max_weight_share,
        bootstrap: intervals.map(|b| BootstrapReport {
            resamples: b.resamples,
            defined: b.defined,
            level: args.level,
            groups: if file.run_of.is_empty() {
                "episodes"
            } else {
                "runs"
            },
            percentile: b.percentile.into(),
            bca: b.bca.map(IntervalReport::from),
        }),
    };
    Ok(serde_json::to_string(&report)?)
}
