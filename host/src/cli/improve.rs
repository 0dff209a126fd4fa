//! `pfsm improve`: iterative improvement of a machine over its Chocolate-6S neighbourhood,
//! simulating the neighbours its traces say are promising (or random ones, for comparison).

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sim_hal::{Mission, RunConfig};

use crate::cli::mission::MissionChoice;
use crate::cli::simulate::parse_length;
use crate::estimate::IntervalSettings;
use crate::improve::{self, output, Progress, Screen, Settings};

#[derive(Debug, Args)]
pub struct ImproveArgs {
    /// The start machine, as an AutoMoDe configuration string (quote it).
    #[arg(long, allow_hyphen_values = true)]
    pub fsm: String,
    /// Run dumps of the start machine (files or directories of `*.bin`); without them its runs
    /// are simulated first, counted in the budget.
    #[arg(value_name = "DUMPS")]
    pub dumps: Vec<PathBuf>,
    /// Simulated runs the loop may spend in all (never exceeded).
    #[arg(long, default_value_t = 200)]
    pub budget: u64,
    /// Seed of the neighbourhoods, the random screening and every run.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output folder (created; must be new or empty).
    #[arg(long)]
    pub out: PathBuf,
    /// How the neighbours to simulate are chosen.
    #[arg(long, value_enum, default_value_t = ScreenArg::Ope)]
    pub screen: ScreenArg,
    /// Runs per simulated machine.
    #[arg(long, default_value_t = 10)]
    pub runs: u32,
    /// Runs of each screening's first candidate, for a stronger acceptance test where an
    /// improvement is likeliest (default: --runs).
    #[arg(long)]
    pub top_runs: Option<u32>,
    /// Most neighbours simulated per current machine.
    #[arg(long, default_value_t = 20)]
    pub k: usize,
    /// Under --screen ope, stop once the neighbours estimated better than the current machine
    /// are exhausted, instead of going on down the ranking (up to --k).
    #[arg(long)]
    pub promising_only: bool,
    /// Runs added to an accepted machine's own as soon as it is accepted, against its winning
    /// runs' luck (0: none).
    #[arg(long, default_value_t = 0)]
    pub reference_runs: u32,
    /// Level of the one-sided Mann–Whitney test a neighbour must pass to be accepted.
    #[arg(long, default_value_t = improve::acceptance::ALPHA)]
    pub alpha: f64,
    /// Bootstrap resamples for the interval of each simulated neighbour's estimate (0: none).
    #[arg(long, default_value_t = 200)]
    pub resamples: usize,
    /// Robots in the swarm.
    #[arg(long, default_value_t = 20)]
    pub robots: usize,
    /// Run length: seconds (`120`, `120s`) or control steps (`1200steps`), 10 steps/s.
    #[arg(long, default_value = "120s")]
    pub length: String,
    /// Simulations run at once (0 = one per core). Does not change the result.
    #[arg(long, default_value_t = 0)]
    pub jobs: usize,
    /// Print the report as JSON (`best`, `best_mean`, `simulations`, `history`, ...).
    #[arg(long)]
    pub json: bool,
    #[command(flatten)]
    pub mission: MissionChoice,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ScreenArg {
    /// Rank the neighbours by off-policy estimate from the current machine's traces.
    Ope,
    /// Choose the neighbours at random.
    Random,
}

fn mission_name(kind: pfsm_shared::trace::MissionKind) -> &'static str {
    use pfsm_shared::trace::MissionKind;
    match kind {
        MissionKind::Foraging => "foraging",
        MissionKind::Aggregation => "aggregation",
        MissionKind::GridExploration => "grid-exploration",
    }
}

/// Runs `pfsm improve`.
pub fn run(args: ImproveArgs) -> Result<i32> {
    let start = crate::cli::fsm::parse_arg(&args.fsm)?;
    let data = if args.dumps.is_empty() {
        None
    } else {
        let files = crate::dump::expand(&args.dumps)?;
        Some(crate::episode::load(&files)?)
    };
    let chosen = args.mission.mission;
    if let Some(d) = &data {
        if d.mission.mission != chosen.kind() {
            anyhow::bail!(
                "the dumps are runs of the {} mission but --mission is {}: improve a machine on \
                 the mission its dumps come from",
                mission_name(d.mission.mission),
                mission_name(chosen.kind())
            );
        }
    }
    let mission = Mission {
        robots: args.robots,
        steps: parse_length(&args.length)?,
        ..chosen.mission()
    };
    let mut settings = Settings::new(args.budget, args.seed, RunConfig::new(mission));
    settings.screen = match args.screen {
        ScreenArg::Ope => Screen::Ope,
        ScreenArg::Random => Screen::Random,
    };
    settings.runs = args.runs;
    settings.top_runs = args.top_runs;
    settings.k = args.k;
    settings.beyond_promising = !args.promising_only;
    settings.reference_runs = args.reference_runs;
    settings.alpha = args.alpha;
    settings.jobs = args.jobs;
    settings.interval = (args.resamples > 0).then_some(IntervalSettings {
        resamples: args.resamples,
        level: 0.95,
        seed: 1,
        ..Default::default()
    });
    // Every input is checked before the output folder is made or anything is simulated.
    improve::search::check(&start, data.as_ref(), &settings)?;
    crate::design::output::prepare(&args.out)
        .with_context(|| format!("output folder {}", args.out.display()))?;

    let bar = ProgressBar::with_draw_target(Some(args.budget), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} simulations, {msg} {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let outcome = improve::improve(&start, data, &settings, Some(&args.out), &|p| match p {
        Progress::Simulated { simulations, .. } => bar.set_position(simulations),
        Progress::Screened {
            iteration,
            neighbours,
            candidates,
        } => bar.set_message(format!(
            "machine {iteration}: {candidates} of {neighbours} neighbours to try,"
        )),
        Progress::Accepted { iteration, mean } => {
            bar.println(format!("accepted machine {iteration}: mean {mean:.2}"))
        }
    });
    bar.finish_and_clear();
    let outcome = outcome?;
    output::write(&args.out, &outcome)?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&output::report(&outcome))?
        );
        return Ok(0);
    }
    let mut out = String::new();
    let best = outcome.best();
    let _ = writeln!(
        out,
        "screen {}, {} of {} simulations, stopped: {}",
        settings.screen.name(),
        outcome.simulations,
        settings.budget,
        outcome.stop.name()
    );
    let _ = writeln!(
        out,
        "{:>4} {:>9} {:>11}  change",
        "step", "mean", "simulations"
    );
    for (i, h) in outcome.history.iter().enumerate() {
        let change = h.change.map_or("start".to_string(), |c| c.to_string());
        let _ = writeln!(
            out,
            "{i:>4} {:>9.3} {:>11}  {change}",
            h.mean, h.simulations
        );
    }
    let _ = writeln!(out, "best {}", best.machine);
    let _ = writeln!(
        out,
        "{} neighbours screened, {} machines simulated; files in {}",
        outcome.neighbours.len(),
        outcome.simulated.len(),
        args.out.display()
    );
    print!("{out}");
    Ok(0)
}
