//! `pfsm values`: what the behaviour data say about each state of the machine that ran.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Result;
use serde::Serialize;

use super::estimate::{load, write_data, write_rewards, DataArgs};
use super::json::{DataReport, RewardsReport};
use super::named;
use crate::estimate::{behaviour_values, prune, Likelihood};
use crate::estimator::Estimator;
use crate::report::OccupancyPlot;

/// `pfsm values --json`: the data read, reward detection and what the data say about each state.
#[derive(Debug, Serialize)]
pub struct ValuesReport {
    #[serde(flatten)]
    pub data: DataReport,
    pub rewards: RewardsReport,
    /// The estimator of `score_without`.
    pub estimator: &'static str,
    pub states: Vec<StateValuesReport>,
}

/// One state of the machine that ran.
#[derive(Debug, Serialize)]
pub struct StateValuesReport {
    pub state: u8,
    /// Its behaviour's name.
    pub behaviour: &'static str,
    /// Episodes visiting it.
    pub episodes: usize,
    /// Its share of all robot-steps.
    pub time_share: f64,
    /// V_b and V_bp (the paper's Algorithm 1).
    pub value: Option<f64>,
    pub proportional_value: Option<f64>,
    /// How often each of its transitions fired.
    pub fired: Vec<u32>,
    /// Visits: episodes starting in it and transitions fired into it.
    pub visits: u64,
    /// Mean steps per visit (`null`: never visited).
    pub mean_visit: Option<f64>,
    /// The estimated score of the machine without it.
    pub score_without: Option<f64>,
}

/// Per state: episodes visiting it, time share, mean steps per visit, V_b and V_bp (the paper's
/// Algorithm 1), how often each transition fired, and the estimated score of the machine
/// without it.
#[derive(Debug, clap::Args)]
pub struct ValuesArgs {
    #[command(flatten)]
    pub data: DataArgs,
    /// The estimator of the score without each state (default: the one the reproduction found
    /// right most often).
    #[arg(long, value_parser = named::<Estimator>(&Estimator::NAMES), default_value_t = Estimator::BEST)]
    pub estimator: Estimator,
    /// Also draw each state's share of control steps into FILE (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
}

/// Runs `pfsm values`.
pub fn run(args: ValuesArgs) -> Result<i32> {
    let data = load(&args.data)?;
    let evidence = crate::cli::estimate::evidence(&args.data, &data)?;
    let values = behaviour_values(&evidence);
    let removals = prune(&evidence, Likelihood::Exact, args.estimator);
    let without = |state: u8| -> Option<f64> {
        removals
            .iter()
            .find(|r| r.state == state)
            .and_then(|r| r.score(args.estimator))
    };
    if let Some(path) = &args.plot {
        let states = data.machine.states();
        let label = |s: u8| format!("S{s} {}", states[s as usize].behaviour.name());
        OccupancyPlot::new(values.iter().map(|v| (label(v.state), v.time_share))).save(path)?;
    }
    if args.data.json {
        let report = ValuesReport {
            data: DataReport::new(&data),
            rewards: RewardsReport::new(&evidence.rewards),
            estimator: args.estimator.name(),
            states: values
                .iter()
                .map(|v| StateValuesReport {
                    state: v.state,
                    behaviour: data.machine.states()[v.state as usize].behaviour.name(),
                    episodes: v.episodes,
                    time_share: v.time_share,
                    value: v.value,
                    proportional_value: v.proportional,
                    fired: v.fired.clone(),
                    visits: v.visits,
                    mean_visit: v.mean_visit(),
                    score_without: without(v.state),
                })
                .collect(),
        };
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(0);
    }
    let mut out = String::new();
    write_data(&mut out, &data);
    write_rewards(&mut out, &evidence.rewards);
    let _ = writeln!(
        out,
        "\n{:<6} {:<15} {:>8} {:>10} {:>7} {:>10} {:>10} {:>10}  fired (per transition)",
        "state",
        "behaviour",
        "episodes",
        "time",
        "visit",
        "V_b",
        "V_bp",
        format!("without:{}", args.estimator.name())
    );
    let option = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.4}"));
    for v in &values {
        let state = &data.machine.states()[v.state as usize];
        let fired: Vec<String> = v
            .fired
            .iter()
            .enumerate()
            .map(|(k, n)| format!("{}.{k}→S{}: {n}", v.state, state.transitions[k].destination))
            .collect();
        let _ = writeln!(
            out,
            "S{:<5} {:<15} {:>8} {:>9.1}% {:>7} {:>10} {:>10} {:>10}  {}",
            v.state,
            state.behaviour.name(),
            v.episodes,
            100.0 * v.time_share,
            v.mean_visit()
                .map_or("-".to_string(), |m| format!("{m:.1}")),
            option(v.value),
            option(v.proportional),
            option(without(v.state)),
            fired.join(", ")
        );
    }
    print!("{out}");
    Ok(0)
}
