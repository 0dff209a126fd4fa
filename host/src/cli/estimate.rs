//! `pfsm estimate`: the score of a modified machine, estimated from the original's run dumps.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{bail, Result};
use serde_json::{json, Value};

use crate::episode::{self, Dataset};
use crate::estimate::{
    evaluate, intervals, EstimateInterval, Estimation, Evidence, IntervalSettings, Likelihood,
    Modification, NoEstimate, Rewards, ScoreEstimate, Setting, Target, Unsupported,
};
use crate::ope::{Diagnostics, Estimate, Evaluation};

/// Where the behaviour data come from, shared by `estimate`, `prune` and `values`.
#[derive(Debug, clap::Args)]
pub struct DataArgs {
    /// Run dumps (a file per run), or directories of `*.bin` run dumps.
    #[arg(required = true, value_name = "DUMPS")]
    pub dumps: Vec<PathBuf>,
    /// Machine-readable output.
    #[arg(long)]
    pub json: bool,
}

/// Estimate the swarm score of a modified machine from the traces of the machine that ran.
#[derive(Debug, clap::Args)]
pub struct EstimateArgs {
    #[command(flatten)]
    pub data: DataArgs,
    /// The target machine as an AutoMoDe string (same states, or one state removed).
    #[arg(long, allow_hyphen_values = true, conflicts_with_all = ["remove_state", "set"])]
    pub target: Option<String>,
    /// Remove this state (with --set, parameters are addressed in the pruned machine).
    #[arg(long, value_name = "R")]
    pub remove_state: Option<u8>,
    /// Set a parameter: STATE.TRANSITION.PARAM=VALUE (e.g. 1.0.p=0.3), or STATE.PARAM=VALUE
    /// for a behaviour parameter (accepted, but the traces cannot support it). Repeatable.
    #[arg(long, value_name = "S.T.P=V")]
    pub set: Vec<Setting>,
    /// How the probability of a logged action is computed.
    #[arg(long, value_enum, default_value_t = Likelihood::Exact)]
    pub likelihood: Likelihood,
    #[command(flatten)]
    pub interval: IntervalArgs,
}

/// How the bootstrap intervals are computed.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct IntervalArgs {
    /// Bootstrap resamples of the runs for the intervals (0: no intervals).
    #[arg(long, default_value_t = 1000)]
    pub resamples: usize,
    /// Confidence level of the intervals.
    #[arg(long, default_value_t = 0.95)]
    pub level: f64,
    /// Seed of the bootstrap resampling.
    #[arg(long = "bootstrap-seed", default_value_t = 1)]
    pub bootstrap_seed: u64,
}

impl IntervalArgs {
    pub fn settings(&self) -> Option<IntervalSettings> {
        (self.resamples > 0).then_some(IntervalSettings {
            resamples: self.resamples,
            level: self.level,
            seed: self.bootstrap_seed,
        })
    }
}

/// Runs `pfsm estimate`; exit code 1 when the target is not supported by the data.
pub fn run(args: EstimateArgs) -> Result<i32> {
    let data = load(&args.data)?;
    let modification = if let Some(text) = &args.target {
        Modification::Machine(Box::new(crate::cli::fsm::parse_arg(text)?))
    } else if let Some(state) = args.remove_state {
        Modification::RemoveState {
            state,
            settings: args.set.clone(),
        }
    } else if !args.set.is_empty() {
        Modification::Set(args.set.clone())
    } else {
        bail!("say what to estimate: --target \"<machine>\", --remove-state R or --set S.T.P=V");
    };
    if !(args.interval.level > 0.0 && args.interval.level < 1.0) {
        bail!("--level {} is not between 0 and 1", args.interval.level);
    }
    let target = Target::new(&data.machine, &modification)?;
    let evidence = Evidence::new(&data);
    let e = evaluate(&evidence, &target, args.likelihood);
    // With one run there is nothing to resample: the intervals say so.
    let bounds = args.interval.settings().map(|settings| {
        intervals(&evidence, &target, &e, &settings).map_err(|why| why.to_string())
    });
    let analyzer = crate::cli::analyzer::estimate(&data, &target);
    if args.data.json {
        let mut report = data_json(&data);
        report["rewards"] = rewards_json(&evidence.rewards);
        report["target"] = json!(target.machine.to_string());
        report["removed_state"] = json!(target.removed);
        report["likelihood"] = json!(args.likelihood.name());
        report["unobservable"] = json!(target
            .unobservable
            .iter()
            .map(|u| u.to_string())
            .collect::<Vec<_>>());
        report["supported"] = json!(e.support.is_ok());
        if let Err(u) = &e.support {
            report["unsupported"] = unsupported_json(u);
        }
        report["estimates"] = Value::Array(
            e.estimates
                .iter()
                .map(|s| {
                    let mut v = score_json(s);
                    add_interval_json(&mut v, s, bounds.as_ref());
                    v
                })
                .collect(),
        );
        if let Some(Err(why)) = &bounds {
            report["intervals_undefined"] = json!(why);
        }
        report["states"] = states_json(&e);
        report["skipped_states"] = json!(e.skipped_states);
        crate::cli::analyzer::add_json(&mut report, &analyzer);
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        let mut out = String::new();
        write_data(&mut out, &data);
        write_rewards(&mut out, &evidence.rewards);
        let _ = writeln!(out, "target     {}", target.machine);
        if let Some(r) = target.removed {
            let _ = writeln!(out, "           (the behaviour without state {r})");
        }
        let _ = writeln!(out, "likelihood {}", args.likelihood);
        for u in &target.unobservable {
            let _ = writeln!(out, "note: {u}");
        }
        if let Err(u) = &e.support {
            let _ = writeln!(
                out,
                "\nthe target is not supported by the data (importance-sampling estimates \
                 undefined):\n  {u}"
            );
        }
        write_estimation(&mut out, &e, bounds.as_ref());
        crate::cli::analyzer::write(&mut out, &analyzer);
        print!("{out}");
    }
    Ok(if e.support.is_ok() { 0 } else { 1 })
}

/// The interval of `s`'s estimator, if computed.
fn interval_of<'a>(
    s: &ScoreEstimate,
    bounds: Option<&'a Result<Vec<EstimateInterval>, String>>,
) -> Option<&'a EstimateInterval> {
    bounds?.as_ref().ok()?.iter().find(|i| i.method == s.method)
}

fn add_interval_json(
    v: &mut Value,
    s: &ScoreEstimate,
    bounds: Option<&Result<Vec<EstimateInterval>, String>>,
) {
    let Some(i) = interval_of(s, bounds) else {
        return;
    };
    match &i.interval {
        Ok(b) => {
            v["interval"] = json!([b.percentile.lower, b.percentile.upper]);
            v["bca"] = b.bca.map_or(Value::Null, |c| json!([c.lower, c.upper]));
            v["resamples_defined"] = json!(b.defined);
        }
        Err(why) => {
            v["interval"] = Value::Null;
            v["interval_undefined"] = json!(why);
        }
    }
}

/// What reward detection found, as JSON.
pub fn rewards_json(r: &Rewards) -> Value {
    let (terminal, zero) = r.fallbacks();
    json!({
        "detector": format!("{:?}", r.detector).to_lowercase(),
        "detection_rate": r.detection_rate(),
        "terminal_fallback_runs": terminal,
        "zero_score_runs": zero,
        "runs": r.runs.iter().map(|run| json!({
            "run": run.run,
            "score": run.score,
            "episodes": run.episodes,
            "events": run.events,
            "detection_rate": run.detection_rate(),
            "calibration": run.calibration,
        })).collect::<Vec<_>>(),
    })
}

/// One line on reward detection.
pub fn write_rewards(out: &mut String, r: &Rewards) {
    let (terminal, zero) = r.fallbacks();
    let rate = r
        .detection_rate()
        .map_or("undefined (no run scored)".to_string(), |v| {
            format!("{v:.3}")
        });
    let _ = writeln!(
        out,
        "rewards    per robot and step from the traces ({:?}): {} events per unit of score; \
         {terminal} runs without events (terminal F/n), {zero} runs scored 0",
        r.detector, rate
    );
}

/// Reads the dumps, with errors naming the file.
pub fn load(args: &DataArgs) -> Result<Dataset> {
    let files = crate::dump::expand(&args.dumps)?;
    Ok(episode::load(&files)?)
}

/// How many episodes were read, excluded and why, and the damage per dump.
pub fn write_data(out: &mut String, data: &Dataset) {
    let _ = writeln!(out, "behaviour  {}", data.machine);
    let damaged: u64 = data.dumps.iter().map(|d| d.damaged_frames).sum();
    let gaps: u64 = data.dumps.iter().map(|d| d.gaps).sum();
    let faults: usize = data.dumps.iter().map(|d| d.faults).sum();
    let _ = writeln!(
        out,
        "data       {} dumps, {} runs, {} episodes used, {} excluded; {} damaged frames, {} \
         sequence gaps, {} device faults",
        data.dumps.len(),
        data.runs.len(),
        data.episodes.len(),
        data.excluded.len(),
        damaged,
        gaps,
        faults
    );
    const SHOWN: usize = 10;
    for x in data.excluded.iter().take(SHOWN) {
        let run = x.run.map_or("?".to_string(), |r| r.to_string());
        let _ = writeln!(
            out,
            "  excluded {}: run {run}, robot {}: {}",
            x.path.display(),
            x.robot,
            x.why
        );
    }
    if data.excluded.len() > SHOWN {
        let _ = writeln!(out, "  ... and {} more", data.excluded.len() - SHOWN);
    }
}

/// The data summary as JSON.
pub fn data_json(data: &Dataset) -> Value {
    json!({
        "behaviour": data.machine.to_string(),
        "runs": data.runs.len(),
        "episodes": data.episodes.len(),
        "mean_score": data.mean_score(),
        "excluded": data.excluded.iter().map(|x| json!({
            "path": x.path.display().to_string(),
            "run": x.run,
            "robot": x.robot,
            "why": x.why.to_string(),
        })).collect::<Vec<_>>(),
        "dumps": data.dumps.iter().map(|d| json!({
            "path": d.path.display().to_string(),
            "run": d.run,
            "episodes": d.episodes,
            "excluded": d.excluded,
            "damaged_frames": d.damaged_frames,
            "unknown_frames": d.unknown_frames,
            "truncated_bytes": d.truncated_bytes,
            "sequence_gaps": d.gaps,
            "faults": d.faults,
            "overflows": d.overflows,
        })).collect::<Vec<_>>(),
    })
}

fn write_estimation(
    out: &mut String,
    e: &Estimation,
    bounds: Option<&Result<Vec<EstimateInterval>, String>>,
) {
    let _ = writeln!(
        out,
        "\n{:<15} {:>12} {:>9} {:>8} {:>10} {:>22}",
        "estimator", "score", "ESS", "nonzero", "max share", "95% interval"
    );
    for s in &e.estimates {
        let interval = match interval_of(s, bounds).map(|i| &i.interval) {
            Some(Ok(b)) => format!("[{:.2}, {:.2}]", b.percentile.lower, b.percentile.upper),
            Some(Err(_)) | None if bounds.is_some() && s.score.is_ok() => "undefined".into(),
            _ => "-".into(),
        };
        let _ = writeln!(out, "{} {interval:>22}", score_line(s));
    }
    if let Some(Err(why)) = bounds {
        let _ = writeln!(out, "  intervals: undefined: {why}");
    }
    let undefined: Vec<&ScoreEstimate> = e.estimates.iter().filter(|s| s.score.is_err()).collect();
    for s in undefined {
        if let Err(why) = s.score {
            let _ = writeln!(out, "  {}: undefined: {why}", s.method);
        }
    }
    if !e.skipped_states.is_empty() {
        let _ = writeln!(
            out,
            "target states {:?} are never visited in the behaviour data: left out of ois/wis/pwis",
            e.skipped_states
        );
    }
    let _ = writeln!(
        out,
        "\n{:<6} {:<6} {:>8} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8}",
        "state", "(was)", "episodes", "V_b", "V_bp", "v_ois", "v_wis", "v_pwis", "ESS"
    );
    for s in &e.states {
        let _ = writeln!(
            out,
            "{:<6} {:<6} {:>8} {:>10} {:>10} {:>10} {:>10} {:>10} {:>8.1}",
            s.state,
            s.behaviour_state,
            s.episodes,
            option(s.behaviour_value),
            option(s.behaviour_proportional),
            evaluation_value(&s.ois),
            evaluation_value(&s.wis),
            evaluation_value(&s.pwis),
            s.wis.diagnostics.effective_sample_size
        );
    }
}

/// One line of the estimator table.
pub fn score_line(s: &ScoreEstimate) -> String {
    let score = match s.score {
        Ok(v) => format!("{v:.4}"),
        Err(_) => "undefined".to_string(),
    };
    let (ess, nonzero, share) = diagnostics_columns(s.diagnostics.as_ref());
    let weakest = s
        .weakest_state
        .map_or(String::new(), |j| format!("  (state {j})"));
    format!(
        "{:<15} {:>12} {:>9} {:>8} {:>10}{weakest}",
        s.method.name(),
        score,
        ess,
        nonzero,
        share
    )
}

fn diagnostics_columns(d: Option<&Diagnostics>) -> (String, String, String) {
    match d {
        None => ("-".into(), "-".into(), "-".into()),
        Some(d) => (
            format!("{:.1}", d.effective_sample_size),
            format!("{}/{}", d.nonzero, d.episodes),
            d.max_weight_share
                .map_or("-".to_string(), |m| format!("{m:.3}")),
        ),
    }
}

fn option(v: Option<f64>) -> String {
    v.map_or("-".to_string(), |v| format!("{v:.4}"))
}

fn evaluation_value(e: &Evaluation) -> String {
    match e.estimate {
        Estimate::Value(v) => format!("{v:.4}"),
        Estimate::Undefined { .. } => "undefined".to_string(),
    }
}

fn diagnostics_json(d: &Diagnostics) -> Value {
    json!({
        "episodes": d.episodes,
        "nonzero": d.nonzero,
        "effective_sample_size": d.effective_sample_size,
        "max_weight_share": d.max_weight_share,
    })
}

fn estimate_json(e: &Estimate) -> Value {
    match e {
        Estimate::Value(v) => json!(v),
        Estimate::Undefined { reason } => json!({ "undefined": reason.to_string() }),
    }
}

/// One estimator's result as JSON: `score` is a number or `{"undefined": reason}`.
pub fn score_json(s: &ScoreEstimate) -> Value {
    json!({
        "estimator": s.method.name(),
        "score": match &s.score {
            Ok(v) => json!(v),
            Err(why) => json!({ "undefined": why.to_string(), "unsupported": matches!(why, NoEstimate::Unsupported(_)) }),
        },
        "diagnostics": s.diagnostics.as_ref().map(diagnostics_json),
        "weakest_state": s.weakest_state,
    })
}

fn states_json(e: &Estimation) -> Value {
    Value::Array(
        e.states
            .iter()
            .map(|s| {
                json!({
                    "state": s.state,
                    "behaviour_state": s.behaviour_state,
                    "episodes": s.episodes,
                    "behaviour_value": s.behaviour_value,
                    "behaviour_proportional": s.behaviour_proportional,
                    "ois": estimate_json(&s.ois.estimate),
                    "wis": estimate_json(&s.wis.estimate),
                    "pwis": estimate_json(&s.pwis.estimate),
                    "wis_diagnostics": diagnostics_json(&s.wis.diagnostics),
                    "pwis_diagnostics": diagnostics_json(&s.pwis.diagnostics),
                })
            })
            .collect(),
    )
}

/// An unsupported action as JSON.
pub fn unsupported_json(u: &Unsupported) -> Value {
    json!({
        "message": u.to_string(),
        "episode": u.episode,
        "run": u.run,
        "robot": u.robot,
        "step": u.step,
        "state": u.state,
        "action": crate::episode::action_name(u.action),
        "probability": u.probability,
    })
}
