//! `pfsm fsm ...`: look at machines written as AutoMoDe strings.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use pfsm_shared::{parse, Behaviour, Condition, Machine};
use serde::Serialize;

#[derive(Debug, Args)]
pub struct FsmArgs {
    #[command(subcommand)]
    pub command: FsmCommand,
}

#[derive(Debug, Subcommand)]
pub enum FsmCommand {
    /// Print a machine's states, behaviours, parameters and transitions with decoded destinations.
    Show {
        /// The AutoMoDe configuration string (quote it).
        #[arg(allow_hyphen_values = true)]
        machine: String,
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
    /// Print a machine as a Graphviz DOT graph (`pfsm fsm dot "..." | dot -Tsvg > m.svg`).
    Dot {
        /// The AutoMoDe configuration string (quote it).
        #[arg(allow_hyphen_values = true)]
        machine: String,
    },
    /// Check a file of machines, one per line; report every invalid line; exit 1 if any.
    Check {
        file: PathBuf,
        /// Machine-readable output, one JSON object per line.
        #[arg(long)]
        json: bool,
    },
}

/// Runs `pfsm fsm`; returns the process exit code.
pub fn run(args: FsmArgs) -> Result<i32> {
    match args.command {
        FsmCommand::Show { machine, json } => {
            let m = parse_arg(&machine)?;
            if json {
                println!("{}", serde_json::to_string_pretty(&machine_report(&m))?);
            } else {
                print!("{}", describe(&m));
            }
            Ok(0)
        }
        FsmCommand::Dot { machine } => {
            print!("{}", dot(&parse_arg(&machine)?));
            Ok(0)
        }
        FsmCommand::Check { file, json } => check(&file, json),
    }
}

/// Parses a machine given on the command line, with the error naming the token.
pub fn parse_arg(text: &str) -> Result<Machine> {
    parse(text).map_err(|e| anyhow::anyhow!("invalid machine: {e}"))
}

/// A condition in words, e.g. `BlackFloor(β=0.54)`.
pub fn condition_label(c: &Condition) -> String {
    match *c {
        Condition::BlackFloor { beta }
        | Condition::GrayFloor { beta }
        | Condition::WhiteFloor { beta }
        | Condition::FixedProbability { beta } => format!("{}(β={beta})", c.name()),
        Condition::NeighborsCount { xi, eta } | Condition::InvertedNeighborsCount { xi, eta } => {
            let exec = Condition::effective_xi(xi);
            if exec == xi {
                format!("{}(ξ={xi}, η={eta})", c.name())
            } else {
                format!("{}(ξ={xi} → {exec}, η={eta})", c.name())
            }
        }
    }
}

/// A behaviour in words, e.g. `Exploration(rwm=5)`; truncated values shown as executed.
pub fn behaviour_label(b: &Behaviour) -> String {
    match *b {
        Behaviour::Exploration { rwm } => {
            let exec = Behaviour::effective_rwm(rwm);
            if exec as f64 == rwm {
                format!("Exploration(rwm={rwm})")
            } else {
                format!("Exploration(rwm={rwm} → {exec})")
            }
        }
        Behaviour::Attraction { att: g } | Behaviour::Repulsion { rep: g } => {
            let exec = Behaviour::effective_gain(g);
            let name = b.name();
            if exec as f64 == g {
                format!("{name}(α={g})")
            } else {
                format!("{name}(α={g} → {exec})")
            }
        }
        _ => b.name().to_owned(),
    }
}

fn describe(m: &Machine) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} state{}; state 0 is initial",
        m.len(),
        if m.len() == 1 { "" } else { "s" }
    );
    for (i, state) in m.states().iter().enumerate() {
        let _ = writeln!(s, "S{i}  {}", behaviour_label(&state.behaviour));
        if state.transitions.is_empty() {
            let _ = writeln!(s, "      (no transitions: never leaves)");
        }
        for (j, t) in state.transitions.iter().enumerate() {
            let _ = writeln!(
                s,
                "  {i}.{j}  → S{}  on {}",
                t.destination,
                condition_label(&t.condition)
            );
        }
    }
    let _ = writeln!(s, "canonical: {m}");
    s
}

/// `pfsm fsm show --json`: the machine's states and its canonical string.
#[derive(Debug, Serialize)]
pub struct MachineReport {
    pub states: Vec<StateReport>,
    /// The machine as AutoMoDe writes it.
    pub canonical: String,
}

/// One state of a machine.
#[derive(Debug, Serialize)]
pub struct StateReport {
    /// S0, S1, ... as numbered in the string.
    pub index: usize,
    pub behaviour: BehaviourReport,
    pub transitions: Vec<TransitionReport>,
}

/// A state's behaviour.
#[derive(Debug, Serialize)]
pub struct BehaviourReport {
    /// AutoMoDe's behaviour number (`--s<i>`).
    pub id: u8,
    pub name: &'static str,
    /// Its one parameter, keyed by AutoMoDe's name for it (`rwm`, `att`, `rep`), if it has one.
    #[serde(flatten)]
    pub parameter: BTreeMap<&'static str, f64>,
}

/// One outgoing transition.
#[derive(Debug, Serialize)]
pub struct TransitionReport {
    /// Its index among the state's transitions.
    pub index: usize,
    /// The state it leads to.
    pub destination: u8,
    pub condition: ConditionReport,
}

/// A transition's condition.
#[derive(Debug, Serialize)]
pub struct ConditionReport {
    /// AutoMoDe's condition number (`--c<i>x<j>`).
    pub id: u8,
    pub name: &'static str,
    /// The probability parameter.
    pub p: f64,
    /// The neighbour-count slope of the two neighbour conditions; absent for the others.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub w: Option<f64>,
}

/// `pfsm fsm check --json`: one line per line of the file.
#[derive(Debug, Serialize)]
pub struct CheckLine {
    /// 1-based line number.
    pub line: usize,
    pub valid: bool,
    /// States of a valid machine; absent for an invalid one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub states: Option<usize>,
    /// Why the line is invalid (token and position); absent for a valid one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

fn machine_report(m: &Machine) -> MachineReport {
    let states = m
        .states()
        .iter()
        .enumerate()
        .map(|(i, s)| StateReport {
            index: i,
            behaviour: BehaviourReport {
                id: s.behaviour.id(),
                name: s.behaviour.name(),
                parameter: s
                    .behaviour
                    .param()
                    .map(|(p, v, _)| (p.name(), v))
                    .into_iter()
                    .collect(),
            },
            transitions: s
                .transitions
                .iter()
                .enumerate()
                .map(|(j, t)| TransitionReport {
                    index: j,
                    destination: t.destination,
                    condition: ConditionReport {
                        id: t.condition.id(),
                        name: t.condition.name(),
                        p: t.condition.p().0,
                        w: t.condition.w().map(|(w, _)| w),
                    },
                })
                .collect(),
        })
        .collect();
    MachineReport {
        states,
        canonical: m.to_string(),
    }
}

/// Graphviz DOT of the machine: one node per state, one edge per transition, labelled `j: condition`.
pub fn dot(m: &Machine) -> String {
    let mut s = String::from("digraph pfsm {\n  rankdir=LR;\n  node [shape=box, style=rounded];\n");
    for (i, state) in m.states().iter().enumerate() {
        let peripheries = if i == 0 { ", peripheries=2" } else { "" };
        let _ = writeln!(
            s,
            "  s{i} [label=\"S{i}\\n{}\"{peripheries}];",
            escape(&behaviour_label(&state.behaviour))
        );
    }
    for (i, state) in m.states().iter().enumerate() {
        for (j, t) in state.transitions.iter().enumerate() {
            let _ = writeln!(
                s,
                "  s{i} -> s{} [label=\"{i}.{j} {}\"];",
                t.destination,
                escape(&condition_label(&t.condition))
            );
        }
    }
    s.push_str("}\n");
    s
}

fn escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

fn check(file: &PathBuf, json: bool) -> Result<i32> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("cannot read {}", file.display()))?;
    let mut invalid = 0usize;
    let mut valid = 0usize;
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        match parse(line) {
            Ok(m) => {
                valid += 1;
                if json {
                    println!(
                        "{}",
                        serde_json::to_string(&CheckLine {
                            line: i + 1,
                            valid: true,
                            states: Some(m.len()),
                            error: None,
                        })?
                    );
                }
            }
            Err(e) => {
                invalid += 1;
                if json {
                    println!(
                        "{}",
                        serde_json::to_string(&CheckLine {
                            line: i + 1,
                            valid: false,
                            states: None,
                            error: Some(e.to_string()),
                        })?
                    );
                } else {
                    println!("{}:{}: {e}", file.display(), i + 1);
                }
            }
        }
    }
    if !json {
        eprintln!(
            "{valid} valid, {invalid} invalid machine{}",
            if invalid == 1 { "" } else { "s" }
        );
    }
    Ok(if invalid > 0 { 1 } else { 0 })
}
