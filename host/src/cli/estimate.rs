//! `pfsm estimate`: the score of a modified machine, estimated from the original's run dumps.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{bail, Result};
use serde::Serialize;

use super::json::{
    analyzer_reports, AnalyzerReport, DataReport, RewardsReport, ScoreReport, StateReport,
    UnsupportedReport,
};
use crate::episode::{self, Dataset};
use crate::estimate::world::{World, WorldSource};
use crate::estimate::{
    evaluate, intervals, Change, EstimateInterval, Estimation, Estimator, Evidence,
    IntervalSettings, Likelihood, ModelResampling, Modification, Rewards, ScoreEstimate, Setting,
    StructuralError, Target, VisitStretch,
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
    /// What the model knows of long visits besides the traces: `simulated` also runs each
    /// behaviour state alone in the simulated arena of the data's mission (4 runs each), for the
    /// states a target keeps its robots in far longer than the data did; `traces`, nothing else.
    #[arg(long, value_enum, default_value_t = WorldSource::Simulated)]
    pub world: WorldSource,
}

/// The data condensed for the estimators, with the world `args` asks for.
pub fn evidence(args: &DataArgs, data: &Dataset) -> Result<Evidence> {
    let mut evidence = Evidence::new(data);
    evidence.world = World::of(data, args.world)
        .map_err(|e| anyhow::anyhow!("{e} (`--world traces` estimates from the traces alone)"))?;
    Ok(evidence)
}

/// `pfsm estimate --json`: the data read, the target, every estimate (the analyzer port's rows
/// last) and the per-state values.
#[derive(Debug, Serialize)]
pub struct EstimateReport {
    #[serde(flatten)]
    pub data: DataReport,
    pub rewards: RewardsReport,
    /// The target machine (AutoMoDe string).
    pub target: String,
    /// The behaviour state removed, if any.
    pub removed_state: Option<u8>,
    /// `exact` or `analyzer`.
    pub likelihood: &'static str,
    /// Changes the likelihood cannot see.
    pub unobservable: Vec<String>,
    /// Whether the data support the target.
    pub supported: bool,
    /// The first target action the behaviour never takes; absent when supported.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub unsupported: Option<UnsupportedReport>,
    pub estimates: Vec<ScoreReport>,
    /// Why no interval could be computed; absent otherwise.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub intervals_undefined: Option<String>,
    /// The model's interval with its structural error; absent without a calibration or a
    /// model interval.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub structural: Option<StructuralReport>,
    pub states: Vec<StateReport>,
    /// Per behaviour state the target keeps and the data visit: how much longer the target's
    /// visits last than the data's (`estimate::stretch`).
    pub visits: Vec<VisitReport>,
    /// Behaviour states the target keeps but the data never ran: the model takes their chain
    /// from the world's alone runs where the target reaches them (undefined with `--world
    /// traces`).
    pub unexecuted_states: Vec<u8>,
    /// The state stretched most, when its stretch is above the extrapolation threshold.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub extrapolation: Option<VisitReport>,
    /// Target states never visited in the behaviour data.
    pub skipped_states: Vec<u8>,
    pub analyzer: AnalyzerReport,
}

/// One state's visits in the data and under the target.
#[derive(Clone, Debug, Serialize)]
pub struct VisitReport {
    /// The behaviour state.
    pub state: u8,
    /// Visits in the data.
    pub visits: u64,
    /// Mean steps per visit in the data.
    pub data_visit: f64,
    /// Expected steps per visit under the target; `null` when the target never leaves the
    /// state where the data were.
    pub target_visit: Option<f64>,
    /// The stretch ℓ_b / ℓ_π; `null` when the target never leaves.
    pub stretch: Option<f64>,
    /// Whether the stretch is above the extrapolation threshold.
    pub extrapolates: bool,
}

impl VisitReport {
    fn new(s: &VisitStretch) -> VisitReport {
        let finite = |x: f64| x.is_finite().then_some(x);
        VisitReport {
            state: s.state,
            visits: s.visits,
            data_visit: s.data_visit,
            target_visit: finite(s.target_visit()),
            stretch: finite(s.factor),
            extrapolates: s.extrapolates(),
        }
    }
}

/// The note that the target's visits to a state are far longer than the data's.
pub fn extrapolation_note(s: &VisitStretch) -> String {
    let under = if s.factor.is_finite() {
        format!(
            "about {:.1} under the target (x{:.1})",
            s.target_visit(),
            s.factor
        )
    } else {
        "the target never leaves it where the data were".to_owned()
    };
    format!(
        "the target stays in state {} far longer per visit than the data's robots did ({:.1} \
         steps per visit in the data, {under}): the model and the doubly robust estimators \
         extrapolate its behaviour beyond the visits the data hold, where errors are largest",
        s.state, s.data_visit
    )
}

/// The model's interval once its structural error is added (`estimate::structural`).
#[derive(Debug, Serialize)]
pub struct StructuralReport {
    /// `removal` or `parameter`: the kind of change whose factor was used.
    pub change: Change,
    /// b: the structural term is b times the naive estimate.
    pub factor: f64,
    /// `[lower, upper]`: the bootstrap interval of the model widened by b·|naive|.
    pub interval: [f64; 2],
    /// Where the calibration comes from.
    pub source: String,
}

/// The calibration `--structural-error` names, or the built-in one of `mission` and `world`.
fn structural_error(
    arg: Option<&str>,
    mission: pfsm_shared::trace::MissionKind,
    world: WorldSource,
) -> Result<Option<StructuralError>> {
    Ok(match arg {
        Some("none") => None,
        Some(path) => Some(StructuralError::read(std::path::Path::new(path))?),
        None => crate::estimate::structural::builtin(mission, world),
    })
}

/// The model's structural interval for `target`, if a calibration and a model interval exist.
fn structural_report(
    calibration: Option<&StructuralError>,
    target: &Target,
    e: &Estimation,
    bounds: Option<&Result<Vec<EstimateInterval>, String>>,
    range: (f64, f64),
) -> Option<StructuralReport> {
    let calibration = calibration?;
    let model = e.get(Estimator::Model);
    let estimate = *model.score.as_ref().ok()?;
    let naive = *e.get(Estimator::Naive).score.as_ref().ok()?;
    let interval = interval_of(model, bounds)?.interval.as_ref().ok()?;
    let change = if target.removed.is_some() {
        Change::Removal
    } else {
        Change::Parameter
    };
    let (lo, hi) = calibration.widen(
        change,
        estimate,
        (interval.percentile.lower, interval.percentile.upper),
        naive,
        range,
    )?;
    Some(StructuralReport {
        change,
        factor: calibration.factor(change)?,
        interval: [lo, hi],
        source: calibration.source.clone(),
    })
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
    #[arg(long, value_parser = super::named::<Likelihood>(&Likelihood::NAMES), default_value_t = Likelihood::Exact)]
    pub likelihood: Likelihood,
    #[command(flatten)]
    pub interval: IntervalArgs,
    /// The model's structural error for its interval: a `structural-error.json` written by
    /// `pfsm reproduce`, or `none`. Default: the calibration that comes with pfsm for the
    /// data's mission (foraging and aggregation).
    #[arg(long, value_name = "FILE|none")]
    pub structural_error: Option<String>,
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
    /// How a resample's model estimate is recomputed: `linear` expands it in the runs'
    /// weights (one refit per run), `refit` refits the model on every resample.
    #[arg(long, value_enum, default_value_t = ModelBootstrap::Linear)]
    pub model_bootstrap: ModelBootstrap,
}

/// `--model-bootstrap`'s values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelBootstrap {
    Linear,
    Refit,
}

impl From<ModelBootstrap> for ModelResampling {
    fn from(m: ModelBootstrap) -> Self {
        match m {
            ModelBootstrap::Linear => ModelResampling::Linear,
            ModelBootstrap::Refit => ModelResampling::Refit,
        }
    }
}

impl IntervalArgs {
    pub fn settings(&self) -> Option<IntervalSettings> {
        (self.resamples > 0).then_some(IntervalSettings {
            resamples: self.resamples,
            level: self.level,
            seed: self.bootstrap_seed,
            model: self.model_bootstrap.into(),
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
    let evidence = evidence(&args.data, &data)?;
    let e = evaluate(&evidence, &target, args.likelihood);
    // With one run there is nothing to resample: the intervals say so.
    let bounds = args.interval.settings().map(|settings| {
        intervals(&evidence, &target, &e, &settings).map_err(|why| why.to_string())
    });
    let calibration = structural_error(
        args.structural_error.as_deref(),
        data.mission.mission,
        args.data.world,
    )?;
    let range = sim_hal::Mission::of(data.mission.mission).score.range();
    let structural = structural_report(calibration.as_ref(), &target, &e, bounds.as_ref(), range);
    let analyzer = crate::cli::analyzer::estimate(&data, &target);
    let stretches = crate::estimate::visit_stretch(&evidence, &target);
    let extrapolation =
        crate::estimate::stretch::longest(&stretches).filter(VisitStretch::extrapolates);
    let unexecuted: Vec<u8> = (0..data.machine.len() as u8)
        .filter(|&s| {
            target.state_of(s).is_some() && evidence.observations.executed[s as usize] == 0
        })
        .collect();
    if args.data.json {
        let (analyzer_rows, analyzer_report) = analyzer_reports(&analyzer);
        let report = EstimateReport {
            data: DataReport::new(&data),
            rewards: RewardsReport::new(&evidence.rewards),
            target: target.machine.to_string(),
            removed_state: target.removed,
            likelihood: args.likelihood.name(),
            unobservable: target.unobservable.iter().map(|u| u.to_string()).collect(),
            supported: e.support.is_ok(),
            unsupported: e.support.as_ref().err().map(UnsupportedReport::new),
            estimates: e
                .estimates
                .iter()
                .map(|s| ScoreReport::with_interval(s, interval_of(s, bounds.as_ref())))
                .chain(analyzer_rows)
                .collect(),
            intervals_undefined: bounds.as_ref().and_then(|b| b.as_ref().err().cloned()),
            structural,
            states: StateReport::all(&e),
            visits: stretches.iter().map(VisitReport::new).collect(),
            unexecuted_states: unexecuted.clone(),
            extrapolation: extrapolation.as_ref().map(VisitReport::new),
            skipped_states: e.skipped_states.clone(),
            analyzer: analyzer_report,
        };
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
        if let Some(s) = &extrapolation {
            let _ = writeln!(out, "note: {}", extrapolation_note(s));
        }
        if !unexecuted.is_empty() && evidence.world.is_some() {
            let _ = writeln!(
                out,
                "note: the data never ran behaviour state(s) {unexecuted:?}: where the target \
                 reaches them, the model follows the simulated runs of their behaviour alone"
            );
        }
        if let Err(u) = &e.support {
            let _ = writeln!(
                out,
                "\nthe target is not supported by the data (importance-sampling estimates \
                 undefined):\n  {u}"
            );
        }
        write_estimation(&mut out, &e, bounds.as_ref());
        if let Some(r) = &structural {
            let _ = writeln!(
                out,
                "model with its structural error (b = {:.3} × naive, {:?}; {}): [{:.2}, {:.2}]",
                r.factor, r.change, r.source, r.interval[0], r.interval[1]
            );
        }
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
