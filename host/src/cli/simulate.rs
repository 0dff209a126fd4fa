//! `pfsm simulate`: swarm runs of one or more machines on a mission, firmware in the loop.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use pfsm_shared::{parse, Machine};
use sim_hal::devices::BusFaults;
use sim_hal::{Faults, Mission, Mode, RunConfig};

use crate::campaign::{Campaign, RunResult, Summary};
use crate::cli::mission::MissionChoice;

#[derive(Debug, Args)]
#[command(group = clap::ArgGroup::new("machines").required(true).args(["fsm", "fsm_file"]))]
pub struct SimulateArgs {
    /// The machine, as an AutoMoDe configuration string (quote it).
    #[arg(long, allow_hyphen_values = true)]
    pub fsm: Option<String>,
    /// A file of machines, one per line (blank lines and lines starting with # are skipped).
    #[arg(long)]
    pub fsm_file: Option<PathBuf>,
    #[command(flatten)]
    pub mission: MissionChoice,
    /// Runs per machine.
    #[arg(long, default_value_t = 10)]
    pub runs: u32,
    /// Seed of the first run; run i is seeded seed + i.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Robots in the swarm.
    #[arg(long, default_value_t = 20)]
    pub robots: usize,
    /// Run length: seconds (`120`, `120s`, `12.5s`) or control steps (`1200steps`), 10 steps/s.
    #[arg(long, default_value = "120s")]
    pub length: String,
    /// Worker threads (0 = one per core).
    #[arg(long, default_value_t = 0)]
    pub jobs: usize,
    /// Directory for one dump per run (`run-NNNNNN.bin`) and `manifest.json`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// How the controller reaches the devices.
    #[arg(long, value_enum, default_value_t = ModeArg::Firmware)]
    pub mode: ModeArg,
    /// Chance that an I²C transaction's address is not acknowledged.
    #[arg(long, default_value_t = 0.0)]
    pub nack_chance: f64,
    /// Chance that a byte on the I²C bus has a bit flipped.
    #[arg(long, default_value_t = 0.0)]
    pub corrupt_chance: f64,
    /// Chance that an I²C transaction is lost to a bus error.
    #[arg(long, default_value_t = 0.0)]
    pub drop_chance: f64,
    /// Robots without a ground module: ids and ranges, e.g. `0,3,5-7`.
    #[arg(long)]
    pub absent_ground: Option<String>,
    /// Machine-readable summary (JSON).
    #[arg(long)]
    pub json: bool,
    /// Print only each run's score, one per line (machine by machine, run by run), e.g. for an
    /// irace target runner.
    #[arg(long, conflicts_with = "json")]
    pub score_only: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ModeArg {
    /// The firmware's drivers over simulated I²C boards.
    Firmware,
    /// The boards' values handed to the controller without the bus.
    Direct,
}

/// Control steps for a `--length` value.
pub fn parse_length(text: &str) -> Result<u32> {
    let t = text.trim();
    let steps = if let Some(n) = t.strip_suffix("steps") {
        n.trim()
            .parse::<u32>()
            .with_context(|| format!("--length {text}: `{n}` is not a whole number of steps"))?
    } else {
        let n = t.strip_suffix('s').unwrap_or(t).trim();
        let seconds: f64 = n.parse().with_context(|| {
            format!("--length {text}: expected seconds (`120s`) or steps (`1200steps`)")
        })?;
        let steps = seconds * 1000.0 / pfsm_shared::robot::CONTROL_PERIOD_MS as f64;
        if !(steps.is_finite() && steps >= 0.0 && steps <= u32::MAX as f64)
            || (steps - steps.round()).abs() > 1e-6
        {
            bail!("--length {text}: not a whole number of 0.1 s control steps");
        }
        steps.round() as u32
    };
    if steps == 0 {
        bail!("--length {text}: a run needs at least one step");
    }
    Ok(steps)
}

/// Robot ids from `0,3,5-7`.
pub fn parse_robots(text: &str) -> Result<Vec<u16>> {
    let mut out = Vec::new();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let id = |s: &str| {
            s.trim()
                .parse::<u16>()
                .with_context(|| format!("--absent-ground: `{s}` is not a robot id"))
        };
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b) = (id(a)?, id(b)?);
                if a > b {
                    bail!("--absent-ground: range `{part}` runs backwards");
                }
                out.extend(a..=b);
            }
            None => out.push(id(part)?),
        }
    }
    out.sort_unstable();
    out.dedup();
    Ok(out)
}

/// The machines of `--fsm` or `--fsm-file`.
fn machines(args: &SimulateArgs) -> Result<Vec<Machine>> {
    if let Some(text) = &args.fsm {
        return Ok(vec![
            parse(text).map_err(|e| anyhow::anyhow!("invalid machine: {e}"))?
        ]);
    }
    let Some(file) = &args.fsm_file else {
        bail!("give --fsm or --fsm-file");
    };
    let text =
        std::fs::read_to_string(file).with_context(|| format!("cannot read {}", file.display()))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        let m = parse(line)
            .map_err(|e| anyhow::anyhow!("{}:{}: invalid machine: {e}", file.display(), i + 1))?;
        out.push(m);
    }
    if out.is_empty() {
        bail!("{}: no machine in the file", file.display());
    }
    Ok(out)
}

/// Runs `pfsm simulate`; returns the process exit code.
pub fn run(args: SimulateArgs) -> Result<i32> {
    let machines = machines(&args)?;
    let mission = Mission {
        robots: args.robots,
        steps: parse_length(&args.length)?,
        ..args.mission.mission.mission()
    };
    let faults = Faults {
        bus: BusFaults {
            nack_chance: args.nack_chance,
            drop_chance: args.drop_chance,
            corrupt_chance: args.corrupt_chance,
        },
        absent_ground: match &args.absent_ground {
            Some(t) => parse_robots(t)?,
            None => Vec::new(),
        },
    };
    let campaign = Campaign {
        machines,
        runs: args.runs,
        seed: args.seed,
        config: RunConfig {
            mission,
            mode: match args.mode {
                ModeArg::Firmware => Mode::Firmware,
                ModeArg::Direct => Mode::Direct,
            },
            faults,
        },
    };
    let total = campaign.machines.len() as u64 * campaign.runs as u64;
    let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
    if total < 2 {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {elapsed} elapsed, eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let results = campaign.run(args.jobs, args.out.as_deref(), &|| bar.inc(1));
    bar.finish_and_clear();
    let results = results?;
    if args.score_only {
        for r in &results {
            println!("{}", r.score);
        }
        return Ok(0);
    }
    let summaries = campaign.summaries(&results);
    if args.json {
        let machines = campaign
            .machines
            .iter()
            .zip(&summaries)
            .enumerate()
            .map(|(m, (machine, s))| MachineScores {
                index: m,
                machine: machine.to_string(),
                summary: s,
                scores: results
                    .iter()
                    .filter(|r| r.machine == m)
                    .map(|r| r.score)
                    .collect(),
            })
            .collect();
        let doc = SimulateReport {
            machines,
            manifest: args
                .out
                .as_ref()
                .map(|dir| dir.join(crate::campaign::MANIFEST)),
        };
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        print!("{}", table(&campaign, &summaries, &results));
        if let Some(dir) = &args.out {
            println!(
                "{} dumps and {} in {}",
                results.len(),
                crate::campaign::MANIFEST,
                dir.display()
            );
        }
    }
    Ok(0)
}

/// `pfsm simulate --json`: per machine, its score statistics and every run's score.
#[derive(Debug, serde::Serialize)]
pub struct SimulateReport<'a> {
    pub machines: Vec<MachineScores<'a>>,
    /// The manifest written; absent without `--out`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub manifest: Option<PathBuf>,
}

/// One machine's runs.
#[derive(Debug, serde::Serialize)]
pub struct MachineScores<'a> {
    /// Its position in the campaign (run numbers `index · runs + i`).
    pub index: usize,
    /// The machine (AutoMoDe string).
    pub machine: String,
    /// Runs, min, median, max, mean and sd of its scores.
    pub summary: &'a Summary,
    /// Its runs' scores, in run order.
    pub scores: Vec<f64>,
}

fn table(campaign: &Campaign, summaries: &[Summary], results: &[RunResult]) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let c = &campaign.config.mission;
    let _ = writeln!(
        s,
        "{}, {} robots, {} steps ({} s), seeds {}..{}",
        c.kind,
        c.robots,
        c.steps,
        c.steps as f64 / 10.0,
        campaign.seed,
        campaign.seed.wrapping_add(campaign.runs as u64 - 1)
    );
    let _ = writeln!(
        s,
        "{:>7} {:>5} {:>12} {:>11} {:>11} {:>11} {:>11}",
        "machine", "runs", "mean", "sd", "min", "median", "max"
    );
    for (m, x) in summaries.iter().enumerate() {
        let _ = writeln!(
            s,
            "{:>7} {:>5} {:>12.3} {:>11.3} {:>11} {:>11} {:>11}",
            m, x.runs, x.mean, x.sd, x.min, x.median, x.max
        );
    }
    let faulted: u64 = results.iter().map(|r| r.faulted_steps).sum();
    if faulted > 0 {
        let _ = writeln!(
            s,
            "robot-steps with a device fault (wheels stopped): {faulted}"
        );
    }
    for (m, machine) in campaign.machines.iter().enumerate() {
        let _ = writeln!(s, "{m:>7}: {machine}");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths() {
        assert_eq!(parse_length("120s").unwrap(), 1200);
        assert_eq!(parse_length("120").unwrap(), 1200);
        assert_eq!(parse_length("12.5s").unwrap(), 125);
        assert_eq!(parse_length("250 s").unwrap(), 2500);
        assert_eq!(parse_length("77steps").unwrap(), 77);
        assert!(parse_length("0.05s").is_err());
        assert!(parse_length("0").is_err());
        assert!(parse_length("-3s").is_err());
        assert!(parse_length("ten").is_err());
        assert!(parse_length("1.5steps").is_err());
    }

    #[test]
    fn robot_lists() {
        assert_eq!(parse_robots("0,3,5-7,3").unwrap(), vec![0, 3, 5, 6, 7]);
        assert!(parse_robots("4-2").is_err());
        assert!(parse_robots("x").is_err());
        assert!(parse_robots("70000").is_err());
    }
}
