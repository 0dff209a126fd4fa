//! `pfsm reproduce`: the paper's two experiments end to end, with no input files needed.

use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use anyhow::Result;
use clap::Args as ClapArgs;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::cli::estimate::ModelBootstrap;
use crate::cli::mission::MissionChoice;
use crate::estimate::world::WorldSource;
use crate::estimate::StructuralError;
use crate::reproduce::{self, Progress, Settings};

#[derive(Debug, ClapArgs)]
pub struct Args {
    /// Folder for every output (tables, figure, CSV/JSON, the designs and behaviour dumps).
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Seed of every random choice (same seed, same results).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// A small run that exercises every stage in seconds (its numbers mean nothing).
    #[arg(long)]
    pub quick: bool,
    #[command(flatten)]
    pub mission: MissionChoice,
    /// Study these machines (one AutoMoDe string per line) instead of designing them.
    #[arg(long)]
    pub fsms: Option<PathBuf>,
    /// Runs of each given machine that make its behaviour data (with --fsms).
    #[arg(long)]
    pub behaviour_runs: Option<u32>,
    /// Design runs (without --fsms).
    #[arg(long)]
    pub design_runs: Option<u32>,
    /// Simulations per design run.
    #[arg(long)]
    pub design_budget: Option<u64>,
    /// Machines to study (those with the most active states).
    #[arg(long)]
    pub machines: Option<usize>,
    /// Runs measuring each modified machine's true score.
    #[arg(long)]
    pub truth_runs: Option<u32>,
    /// Worker threads (0 = one per core).
    #[arg(long, default_value_t = 0)]
    pub jobs: usize,
    /// How the intervals' resamples recompute the model estimate (see `pfsm estimate --help`).
    #[arg(long, value_enum, default_value_t = ModelBootstrap::Linear)]
    pub model_bootstrap: ModelBootstrap,
    /// What the model knows of long visits besides the behaviour traces (see `pfsm estimate
    /// --help`): `simulated` runs each behaviour alone; `traces`, nothing else.
    #[arg(long, value_enum, default_value_t = WorldSource::Simulated)]
    pub world: WorldSource,
    /// Give the model's intervals the structural error of this calibration (a
    /// `structural-error.json` of another reproduction) instead of fitting it on this
    /// reproduction's other machines.
    #[arg(long, value_name = "FILE")]
    pub structural_error: Option<PathBuf>,
    /// Re-estimate the cases of the reproduction in this folder with today's estimators,
    /// keeping its designs, screening and truth runs (no simulation); outputs go to --out.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["quick", "fsms", "behaviour_runs", "design_runs", "design_budget", "machines", "truth_runs"])]
    pub reanalyse: Option<PathBuf>,
}

/// Progress bars on stderr (hidden when stderr is not a terminal; notes are printed anyway).
struct Bars {
    bar: Mutex<Option<ProgressBar>>,
}

impl Progress for Bars {
    fn stage(&self, name: &str, total: u64) {
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
        bar.set_style(
            ProgressStyle::with_template("{msg:24} {bar:40} {pos}/{len} {elapsed} eta {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_message(name.to_owned());
        if let Some(old) = self.bar.lock().expect("progress lock").replace(bar) {
            old.finish_and_clear();
        }
        if ProgressDrawTarget::stderr().is_hidden() {
            eprintln!("pfsm reproduce: {name} ({total})");
        }
    }

    fn tick(&self) {
        if let Some(bar) = self.bar.lock().expect("progress lock").as_ref() {
            bar.inc(1);
        }
    }

    fn note(&self, line: &str) {
        match self.bar.lock().expect("progress lock").as_ref() {
            Some(bar) if !bar.is_hidden() => bar.println(line),
            _ => eprintln!("{line}"),
        }
    }
}

pub fn run(args: Args) -> Result<i32> {
    let started = Instant::now();
    let structural_error = match &args.structural_error {
        Some(path) => Some((
            StructuralError::read(path)?,
            format!("the calibration {}", path.display()),
        )),
        None => None,
    };
    if let Some(earlier) = &args.reanalyse {
        let bars = Bars {
            bar: Mutex::new(None),
        };
        let report = reproduce::reanalyse::reanalyse(
            earlier,
            &args.out,
            args.model_bootstrap.into(),
            args.world,
            structural_error,
            &bars,
        )?;
        if let Some(bar) = bars.bar.lock().expect("progress lock").take() {
            bar.finish_and_clear();
        }
        return Ok(print_report(&report, &args.out, started));
    }
    let mut s = if args.quick {
        Settings::quick(args.out, args.seed)
    } else {
        Settings::full(args.out, args.seed)
    };
    s.mission = args.mission.mission.kind();
    s.fsms = args.fsms;
    s.jobs = args.jobs;
    s.model_resampling = args.model_bootstrap.into();
    s.world = args.world;
    s.structural_error = structural_error;
    if let Some(v) = args.behaviour_runs {
        s.behaviour_runs = v;
    }
    if let Some(v) = args.design_runs {
        s.design_runs = v;
    }
    if let Some(v) = args.design_budget {
        s.design_budget = v;
    }
    if let Some(v) = args.machines {
        s.machines = v;
    }
    if let Some(v) = args.truth_runs {
        s.truth_runs = v;
    }
    let bars = Bars {
        bar: Mutex::new(None),
    };
    let report = reproduce::run(&s, args.quick, &bars)?;
    if let Some(bar) = bars.bar.lock().expect("progress lock").take() {
        bar.finish_and_clear();
    }
    Ok(print_report(&report, &s.out, started))
}

fn print_report(
    report: &reproduce::results::Report,
    out: &std::path::Path,
    started: Instant,
) -> i32 {
    print!("{}", report.tables());
    print!("{}", report.summary());
    println!(
        "Outputs in {}: summary.txt, tables.md, figure.svg, figure.png, cases.csv, machines.csv, results.json.",
        out.display()
    );
    println!("Total runtime: {:.1} s.", started.elapsed().as_secs_f64());
    0
}
