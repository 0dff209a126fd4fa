//! `pfsm design`: designs a machine by iterated F-Race on simulated runs of a mission, writing the
//! design's result and every run's dump into an output folder.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;
use sim_hal::{Mission, Mode, RunConfig};

use crate::cli::mission::MissionChoice;
use crate::cli::simulate::{parse_length, ModeArg};
use crate::design::output::{self, DesignInfo};
use crate::design::{
    design, DesignResult, DesignSettings, DesignStop, Progress, Simulator, Space, SpaceConfig,
    StepTime,
};

#[derive(Debug, Args)]
pub struct DesignArgs {
    /// The mission the machines are designed for.
    #[command(flatten)]
    pub mission: MissionChoice,
    /// The search space.
    #[arg(long, value_enum, default_value_t = SpaceArg::Chocolate6s)]
    pub space: SpaceArg,
    /// Simulated runs the design may spend (never exceeded; irace's minimum is 1350 for
    /// Chocolate-6S).
    #[arg(long, default_value_t = 10_000)]
    pub budget: u64,
    /// Seed of every random choice of the design (the run seeds are drawn from it).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output folder (created; must be new or empty): result files and one dump per run.
    #[arg(long)]
    pub out: PathBuf,
    /// Do not keep the runs' dumps (the result files are still written).
    #[arg(long)]
    pub no_dumps: bool,
    /// Simulations run at once (0 = one per core). Does not change the result.
    #[arg(long, default_value_t = 0)]
    pub jobs: usize,
    /// Robots in the swarm.
    #[arg(long, default_value_t = 20)]
    pub robots: usize,
    /// Run length: seconds (`120`, `120s`, `12.5s`) or control steps (`1200steps`), 10 steps/s.
    #[arg(long, default_value = "120s")]
    pub length: String,
    /// How the controller reaches the devices. The design defaults to `direct`: without faults
    /// both modes make the same runs (the same traces and scores), and direct is 5–10%
    /// faster; `firmware` runs the drivers over the simulated bus as well.
    #[arg(long, value_enum, default_value_t = ModeArg::Direct)]
    pub mode: ModeArg,
    /// How later candidates are sampled around the elites: `mutants` (the default) keep each of
    /// their parent's values with probability 1 − `--mutation-rate` and draw the others from
    /// irace's model; `irace` draws every value, as irace 3.5 does. Mutants designed better in
    /// the measurements of docs/design.md ("Mutants").
    #[arg(long, value_enum, default_value_t = SamplerArg::Mutants)]
    pub sampler: SamplerArg,
    /// With `--sampler mutants`: the probability that a parameter is drawn again.
    #[arg(long, default_value_t = 0.1, value_parser = parse_rate)]
    pub mutation_rate: f64,
    /// Machine-readable report (JSON) on stdout.
    #[arg(long)]
    pub json: bool,
}

/// A rate in (0, 1].
fn parse_rate(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(r) if r > 0.0 && r <= 1.0 => Ok(r),
        _ => Err(format!("`{text}` is not a rate in (0, 1]")),
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SamplerArg {
    /// Mutants of the parent elite.
    Mutants,
    /// irace 3.5's sampling model.
    Irace,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SpaceArg {
    /// Up to 6 states, 4 transitions each.
    #[value(name = "chocolate-6s")]
    Chocolate6s,
    /// The original Chocolate: up to 4 states.
    Chocolate,
}

impl SpaceArg {
    fn name(self) -> &'static str {
        match self {
            SpaceArg::Chocolate6s => "chocolate-6s",
            SpaceArg::Chocolate => "chocolate",
        }
    }

    fn config(self) -> SpaceConfig {
        match self {
            SpaceArg::Chocolate6s => SpaceConfig::CHOCOLATE_6S,
            SpaceArg::Chocolate => SpaceConfig::CHOCOLATE,
        }
    }
}

/// Runs `pfsm design`; returns the process exit code.
pub fn run(args: DesignArgs) -> Result<i32> {
    let mission = args.mission.mission.mission();
    let config = RunConfig {
        mode: match args.mode {
            ModeArg::Firmware => Mode::Firmware,
            ModeArg::Direct => Mode::Direct,
        },
        ..RunConfig::new(Mission {
            robots: args.robots,
            steps: parse_length(&args.length)?,
            ..mission
        })
    };
    // A mission the simulator refuses fails here, before any folder is made.
    sim_hal::World::new(config.mission.clone(), 0).context("cannot simulate this mission")?;
    let space = Space::new(args.space.config()).context("search space")?;
    let mut settings = DesignSettings::new(args.budget, args.seed);
    settings.jobs = match args.jobs {
        0 => std::thread::available_parallelism().map_or(1, usize::from),
        n => n,
    };
    settings.mutation = match args.sampler {
        SamplerArg::Mutants => Some(args.mutation_rate),
        SamplerArg::Irace => None,
    };
    output::prepare(&args.out)?;
    let simulator = if args.no_dumps {
        Simulator::new(config.clone())
    } else {
        Simulator::with_dumps(config.clone(), &args.out)?
    };

    let bar = ProgressBar::with_draw_target(Some(args.budget), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40} {pos}/{len} runs, {msg}, {elapsed} elapsed, eta {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let started = Instant::now();
    let mut used = 0u64;
    let mut runs_time = StepTime::default();
    let result = design(&space, &simulator, &settings, |p| match p {
        Progress::IterationStarted {
            iteration,
            candidates,
            ..
        } => bar.set_message(format!("iteration {iteration}, {candidates} candidates")),
        Progress::Evaluated {
            evaluations_used,
            time,
            ..
        } => {
            runs_time.busy += time.busy;
            runs_time.held += time.held;
            bar.set_position(evaluations_used)
        }
        Progress::IterationFinished(log) => {
            used += log.evaluations;
            let line = format!(
                "iteration {}: {} evaluations ({used} of {}), best c{:06} mean {:.3}, {}",
                log.iteration,
                log.evaluations,
                args.budget,
                log.elites.first().copied().unwrap_or_default(),
                log.mean_scores.first().copied().unwrap_or(f64::NAN),
                timing(started.elapsed().as_secs_f64(), used, args.budget),
            );
            if bar.is_hidden() {
                eprintln!("{line}");
            } else {
                bar.println(line);
            }
        }
    });
    bar.finish_and_clear();
    // The design error's message already holds its causes.
    let result = result.map_err(|e| anyhow::anyhow!("{e}"))?;
    let seconds = started.elapsed().as_secs_f64();
    let info = DesignInfo {
        mission: config.mission.kind.name(),
        space: args.space.name(),
        config: &config,
        settings: &settings,
        dumps: !args.no_dumps,
    };
    output::write(&args.out, &result, &info)?;
    let dump_bytes = simulator.dump_bytes();
    let reused_runs = simulator.reused_runs();

    if args.json {
        let doc = DesignReport {
            summary: output::summary(&result, &info),
            dump_bytes,
            reused_runs,
            iterations_log: output::iteration_log(&result),
            out: &args.out,
            wall_seconds: seconds,
            run_seconds: runs_time.busy,
            held_seconds: runs_time.held,
        };
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        let files = Files {
            dump_bytes,
            reused_runs,
            out: &args.out,
        };
        print!("{}", report(&result, &info, seconds, &files));
        println!("{}", cores_line(runs_time, seconds, settings.jobs));
    }
    Ok(0)
}

/// `pfsm design --json`: `design.json`'s fields, then what only the run itself knows.
#[derive(Serialize)]
struct DesignReport<'a> {
    #[serde(flatten)]
    summary: output::DesignSummary,
    /// Bytes of run dumps written (0 with `--no-dumps`).
    dump_bytes: u64,
    /// With `--no-dumps`: evaluations whose machine executes as one already run on that seed,
    /// answered with that run's score instead of simulating again.
    reused_runs: u64,
    /// `iterations.jsonl`'s lines.
    iterations_log: Vec<output::IterationEntry>,
    out: &'a std::path::Path,
    wall_seconds: f64,
    /// Core seconds the runs took, summed over the runs.
    run_seconds: f64,
    /// Core seconds the race steps held the threads (their wall time × the threads): what is
    /// above `run_seconds` is waiting for a step's last runs.
    held_seconds: f64,
}

fn stop_reason(stop: DesignStop) -> &'static str {
    match stop {
        DesignStop::BudgetExhausted => "budget spent",
        DesignStop::TooFewCandidates => "remaining budget too small for more than N_min candidates",
        DesignStop::NoNewCandidates => "remaining budget too small for new candidates",
        DesignStop::FirstTestUnaffordable => "remaining budget too small for a first test",
        DesignStop::IterationLimit => "iteration limit",
    }
}

/// What the design left on disk, and the runs it did not need to make.
struct Files<'a> {
    dump_bytes: u64,
    reused_runs: u64,
    out: &'a std::path::Path,
}

/// The human report: the iterations with their elites, the final elites, the files.
fn report(result: &DesignResult, info: &DesignInfo<'_>, seconds: f64, files: &Files<'_>) -> String {
    let dump_bytes = files.dump_bytes;
    let mut s = String::new();
    let m = &info.config.mission;
    let _ = writeln!(
        s,
        "{} design: {}, {} robots, {} steps ({} s), budget {}, seed {}",
        info.space,
        info.mission,
        m.robots,
        m.steps,
        m.steps as f64 / 10.0,
        info.settings.budget,
        info.settings.seed
    );
    let mut used = 0;
    for log in &result.iterations {
        used += log.evaluations;
        let _ = writeln!(
            s,
            "iteration {}: budget {}, {} candidates ({} new{}), {} evaluations ({used} so far)",
            log.iteration,
            log.budget,
            log.candidates,
            log.new_candidates,
            if log.soft_restart {
                ", soft restart"
            } else {
                ""
            },
            log.evaluations,
        );
        for (&c, mean) in log.elites.iter().zip(&log.mean_scores) {
            let _ = writeln!(
                s,
                "  {mean:>8.3}  c{c:06}  {}",
                result.candidates[c].machine
            );
        }
    }
    let _ = writeln!(
        s,
        "final elites, best first ({} of {} evaluations used, {}, {:.1} s):",
        result.evaluations_used,
        info.settings.budget,
        stop_reason(result.stop),
        seconds
    );
    for (rank, e) in result.elites.iter().enumerate() {
        let _ = writeln!(
            s,
            "{:>3}  mean {:>8.3} over {:>3} runs  c{:06}  {}",
            rank + 1,
            e.mean_score,
            e.evaluations,
            e.candidate,
            e.machine
        );
    }
    let _ = writeln!(
        s,
        "{} candidates, {} runs{} in {}",
        result.candidates.len(),
        result.evaluations.len(),
        if info.dumps {
            format!(
                " (dumps kept: {:.1} MB, {:.1} kB per run)",
                dump_bytes as f64 / 1e6,
                dump_bytes as f64 / 1e3 / result.evaluations.len().max(1) as f64
            )
        } else {
            format!(
                " (no dumps; {} of them answered by an identical run)",
                files.reused_runs
            )
        },
        files.out.display()
    );
    s
}

/// Where the cores' time went: the runs, the waiting for each race step's last runs, and the
/// design's own work between steps (sampling, tests), on one thread.
fn cores_line(time: StepTime, seconds: f64, jobs: usize) -> String {
    let own = (seconds - time.held / jobs.max(1) as f64).max(0.0);
    format!(
        "cores: {:.1} core-s of runs, {:.1} core-s waiting for a step's last runs, {:.1} s of the design's own work",
        time.busy,
        (time.held - time.busy).max(0.0),
        own
    )
}

/// Elapsed time and the estimated time left, from the runs spent so far out of the budget (an
/// upper estimate: a design may stop before spending all of it).
fn timing(elapsed: f64, used: u64, budget: u64) -> String {
    let left = if used == 0 {
        f64::NAN
    } else {
        elapsed * budget.saturating_sub(used) as f64 / used as f64
    };
    format!("{} elapsed, eta {}", clock(elapsed), clock(left))
}

/// Seconds as `1h02m03s`, `2m03s` or `3s`.
fn clock(seconds: f64) -> String {
    if !seconds.is_finite() {
        return "?".to_string();
    }
    let s = seconds.round() as u64;
    match (s / 3600, s / 60 % 60, s % 60) {
        (0, 0, sec) => format!("{sec}s"),
        (0, min, sec) => format!("{min}m{sec:02}s"),
        (h, min, sec) => format!("{h}h{min:02}m{sec:02}s"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eta_follows_the_share_of_the_budget_spent() {
        assert_eq!(timing(60.0, 1_000, 4_000), "1m00s elapsed, eta 3m00s");
        assert_eq!(timing(0.0, 0, 4_000), "0s elapsed, eta ?");
        assert_eq!(clock(3_723.0), "1h02m03s");
    }
}
