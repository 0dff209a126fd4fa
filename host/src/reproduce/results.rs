//! What a reproduction found, and the files that say it.
//!
//! Per experiment: the normalized squared error (eq. 7) of every estimator on every modified
//! machine, its median and mean, and a Friedman test over the modified machines (blocks) with
//! the estimators as treatments, ranking smaller errors first. An estimator may have no estimate
//! (the data do not support the target, e.g. every robot visited a removed state), so the
//! comparison is made three ways: over the machines every estimator estimated; over all of them
//! with the naive estimate standing in for a missing one; and over all of them with the paper's
//! convention, a missing estimate counting as 0. Per estimator also: how often its 95% bootstrap
//! interval holds the truth, and the Spearman correlation between its estimates and the truths
//! over each machine's modifications.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::experiment::{normalized_squared_error, Estimated, Estimator, Screening};
use super::modifications::{Kind, Modified};
use super::subjects::Subject;
use super::ReproduceError;
use crate::campaign::{summarise, Summary};
use crate::csv_text::CsvText;
use crate::estimate::stretch::VisitStretch;
use crate::estimate::structural::{clamp, widen, CalibrationCase, Change, StructuralError};
use crate::report::{BoxPlot, Group, Panel};
use crate::stats::{friedman, spearman};

/// One modified machine: how it was screened, its truth, the estimates and their errors.
#[derive(Clone, Debug, Serialize)]
pub struct Case {
    #[serde(flatten)]
    pub modified: Modified,
    /// Parameter variations only.
    pub screening: Option<Screening>,
    /// Scores of its truth runs (none for variations screened out).
    pub truth: Option<Summary>,
    pub estimates: Vec<Estimated>,
    /// Normalized squared error of each estimator, in [`Estimator::COMPARED`] order (`None`: no
    /// estimate, or no truth).
    pub errors: Vec<Option<f64>>,
    /// Whether each estimator's interval holds the true mean (`None`: no interval or truth).
    pub covered: Vec<Option<bool>>,
    /// The model's interval with its structural error (see [`structural`]), where the model
    /// has a bootstrap interval and a calibration exists.
    pub structural_interval: Option<(f64, f64)>,
    /// The state whose visits the target stretches most over the data's
    /// ([`crate::estimate::stretch`]); `None` when no state is stretched.
    pub stretch: Option<VisitStretch>,
}

impl Case {
    pub fn new(modified: Modified, estimates: Vec<Estimated>) -> Case {
        Case {
            modified,
            screening: None,
            truth: None,
            errors: vec![None; estimates.len()],
            covered: vec![None; estimates.len()],
            structural_interval: None,
            stretch: None,
            estimates,
        }
    }

    /// Records the truth runs and computes the errors (`resolution`: the score's, see
    /// [`normalized_squared_error`]).
    pub fn set_truth(&mut self, scores: &[f64], resolution: f64) {
        self.set_truth_summary(summarise(scores), resolution);
    }

    /// Records the truth from its summary (a reanalysis keeps the earlier truth runs').
    pub fn set_truth_summary(&mut self, truth: Summary, resolution: f64) {
        self.errors = self
            .estimates
            .iter()
            .map(|e| {
                e.score
                    .as_ref()
                    .ok()
                    .map(|&p| normalized_squared_error(truth.mean, p, resolution))
            })
            .collect();
        self.covered = self
            .estimates
            .iter()
            .map(|e| {
                e.interval
                    .map(|(lo, hi)| lo <= truth.mean && truth.mean <= hi)
            })
            .collect();
        self.truth = Some(truth);
    }

    /// In the comparison: a pruning, or a variation whose score changed.
    pub fn studied(&self) -> bool {
        self.truth.is_some()
    }
}

/// One estimator in one experiment.
#[derive(Clone, Debug, Serialize)]
pub struct EstimatorRow {
    pub estimator: Estimator,
    /// Modified machines it estimated.
    pub defined: usize,
    pub median_error: Option<f64>,
    pub mean_error: Option<f64>,
    /// Mean Friedman rank (1 = smallest error), over the complete blocks.
    pub mean_rank: Option<f64>,
}

/// The Friedman test of one experiment.
#[derive(Clone, Debug, Serialize)]
pub struct FriedmanResult {
    pub blocks: usize,
    pub chi_squared: f64,
    pub df: usize,
    pub p_value: f64,
    pub iman_davenport_f: Option<f64>,
    pub iman_davenport_p: Option<f64>,
}

/// The estimators compared on a set of blocks (modified machines).
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// Modified machines in the comparison (the Friedman blocks).
    pub blocks: usize,
    pub rows: Vec<EstimatorRow>,
    /// `None` with fewer than two blocks.
    pub friedman: Option<FriedmanResult>,
}

/// One experiment's comparison of the estimators, three ways: `strict` keeps only the modified
/// machines every estimator estimated; `fallback` keeps them all, an estimator without an
/// estimate (no support in the data) being charged the naive estimate's error — what a designer
/// who falls back on "nothing changes" would get; `paper` keeps them all with a missing
/// estimate counting as 0, as the paper's analyzer does.
#[derive(Clone, Debug, Serialize)]
pub struct ExperimentResult {
    pub kind: Kind,
    /// Modified machines generated (variations before screening).
    pub generated: usize,
    /// Modified machines compared.
    pub studied: usize,
    pub strict: Comparison,
    pub fallback: Comparison,
    pub paper: Comparison,
    /// Per estimator ([`Estimator::COMPARED`] order): machines with an interval, and the share of
    /// them whose interval holds the truth.
    pub coverage: Vec<(usize, Option<f64>)>,
    /// Per estimator: the mean over machines of the Spearman correlation between its estimates
    /// and the truths of the machine's modifications (machines with at least 3 estimated
    /// modifications whose truths differ), and how many machines that is.
    pub spearman: Vec<(usize, Option<f64>)>,
}

/// Rows and Friedman test over `blocks` (one error per estimator each); `defined` counts each
/// estimator's own estimates among the cases.
fn compare(blocks: &[Vec<f64>], defined: &[usize]) -> Comparison {
    let test = if blocks.len() >= 2 {
        friedman(blocks).ok()
    } else {
        None
    };
    let rows = Estimator::COMPARED
        .iter()
        .enumerate()
        .map(|(i, &estimator)| {
            let errors: Vec<f64> = blocks.iter().map(|b| b[i]).collect();
            let summary = (!errors.is_empty()).then(|| summarise(&errors));
            EstimatorRow {
                estimator,
                defined: defined[i],
                median_error: summary.map(|s| s.median),
                mean_error: summary.map(|s| s.mean),
                mean_rank: test.as_ref().map(|t| t.mean_ranks[i]),
            }
        })
        .collect();
    Comparison {
        blocks: blocks.len(),
        rows,
        friedman: test.map(|t| FriedmanResult {
            blocks: t.blocks,
            chi_squared: t.chi_squared,
            df: t.df,
            p_value: t.p_value,
            iman_davenport_f: t.iman_davenport.as_ref().map(|f| f.f),
            iman_davenport_p: t.iman_davenport.as_ref().map(|f| f.p_value),
        }),
    }
}

/// Compares the estimators on the cases of one experiment.
pub fn experiment(kind: Kind, cases: &[Case], resolution: f64) -> ExperimentResult {
    let of_kind: Vec<&Case> = cases.iter().filter(|c| c.modified.kind == kind).collect();
    let studied: Vec<&Case> = of_kind.iter().copied().filter(|c| c.studied()).collect();
    let defined: Vec<usize> = (0..Estimator::COMPARED.len())
        .map(|i| studied.iter().filter(|c| c.errors[i].is_some()).count())
        .collect();
    let strict: Vec<Vec<f64>> = studied
        .iter()
        .filter_map(|c| c.errors.iter().copied().collect::<Option<Vec<f64>>>())
        .collect();
    // Naive (index 0) is always defined: it is the behaviour data's mean score.
    let fallback: Vec<Vec<f64>> = studied
        .iter()
        .filter_map(|c| {
            let naive = c.errors[0]?;
            Some(c.errors.iter().map(|e| e.unwrap_or(naive)).collect())
        })
        .collect();
    let paper: Vec<Vec<f64>> = studied
        .iter()
        .filter_map(|c| {
            let truth = c.truth?.mean;
            let zero = normalized_squared_error(truth, 0.0, resolution);
            Some(c.errors.iter().map(|e| e.unwrap_or(zero)).collect())
        })
        .collect();
    let coverage = (0..Estimator::COMPARED.len())
        .map(|i| {
            let held: Vec<bool> = studied.iter().filter_map(|c| c.covered[i]).collect();
            let n = held.len();
            (
                n,
                (n > 0).then(|| held.iter().filter(|&&h| h).count() as f64 / n as f64),
            )
        })
        .collect();
    let subjects: std::collections::BTreeSet<usize> =
        studied.iter().map(|c| c.modified.subject).collect();
    let spearman_rows = (0..Estimator::COMPARED.len())
        .map(|i| {
            let rhos: Vec<f64> = subjects
                .iter()
                .filter_map(|&subject| {
                    let pairs: Vec<(f64, f64)> = studied
                        .iter()
                        .filter(|c| c.modified.subject == subject)
                        .filter_map(|c| Some((*c.estimates[i].score.as_ref().ok()?, c.truth?.mean)))
                        .collect();
                    if pairs.len() < 3 {
                        return None;
                    }
                    let (x, y): (Vec<f64>, Vec<f64>) = pairs.into_iter().unzip();
                    spearman(&x, &y)
                })
                .collect();
            let n = rhos.len();
            (n, (n > 0).then(|| rhos.iter().sum::<f64>() / n as f64))
        })
        .collect();
    ExperimentResult {
        kind,
        generated: of_kind.len(),
        studied: studied.len(),
        // In the strict view every estimator estimated every block.
        strict: compare(&strict, &vec![strict.len(); Estimator::COMPARED.len()]),
        fallback: compare(&fallback, &defined),
        paper: compare(&paper, &defined),
        coverage,
        spearman: spearman_rows,
    }
}

/// How the model's intervals fare once its structural error is added (`estimate::structural`).
#[derive(Clone, Debug, Serialize)]
pub struct StructuralReport {
    /// Fitted on every studied case of this reproduction: `structural-error.json`, for
    /// `pfsm estimate --structural-error`.
    pub fitted: StructuralError,
    /// Where the cases' intervals got their factor: `leave-one-machine-out` (each studied
    /// machine's cases from a fit on the other machines' cases) or the file given.
    pub intervals_from: String,
    pub experiments: Vec<StructuralExperiment>,
}

/// One experiment's model intervals with and without the structural term.
#[derive(Clone, Debug, Serialize)]
pub struct StructuralExperiment {
    pub kind: Kind,
    /// Studied cases with a model interval.
    pub cases: usize,
    /// Of those, the ones that got a structural interval, and the share holding the truth.
    pub widened: usize,
    pub coverage: Option<f64>,
    pub median_width: Option<f64>,
    /// The bootstrap intervals' coverage and median width on the same cases.
    pub bootstrap_coverage: Option<f64>,
    pub bootstrap_median_width: Option<f64>,
}

fn change_of(kind: Kind) -> Change {
    match kind {
        Kind::Pruning => Change::Removal,
        Kind::Variation => Change::Parameter,
    }
}

/// The studied cases of `kind` with a model estimate and interval, as calibration cases, with
/// their indices in `cases`.
fn calibration_cases(cases: &[Case], kind: Kind) -> Vec<(usize, CalibrationCase)> {
    let model = Estimator::COMPARED
        .iter()
        .position(|&e| e == Estimator::Model);
    let Some(model) = model else {
        return Vec::new();
    };
    cases
        .iter()
        .enumerate()
        .filter(|(_, c)| c.modified.kind == kind)
        .filter_map(|(i, c)| {
            let e = &c.estimates[model];
            let naive = *c.estimates[0].score.as_ref().ok()?;
            Some((
                i,
                CalibrationCase {
                    estimate: *e.score.as_ref().ok()?,
                    interval: e.interval?,
                    naive,
                    truth: c.truth?.mean,
                },
            ))
        })
        .collect()
}

/// Fits the model's structural error on the studied cases and gives every case its widened
/// interval: from `given` when there is one, else from a fit that leaves the case's own studied
/// machine out (each machine's modifications share its behaviour data, so they are not
/// exchangeable with each other, only with other machines').
pub fn structural(
    cases: &mut [Case],
    given: Option<(&StructuralError, &str)>,
    level: f64,
    range: (f64, f64),
    source: String,
) -> StructuralReport {
    let kinds = [Kind::Pruning, Kind::Variation];
    let all: Vec<Vec<(usize, CalibrationCase)>> =
        kinds.iter().map(|&k| calibration_cases(cases, k)).collect();
    let strip = |v: &[(usize, CalibrationCase)]| v.iter().map(|x| x.1).collect::<Vec<_>>();
    let fitted = StructuralError::fit(&strip(&all[0]), &strip(&all[1]), level, source);
    let mut experiments = Vec::new();
    for (&kind, of_kind) in kinds.iter().zip(&all) {
        let change = change_of(kind);
        let (mut covered, mut widths, mut boot_covered, mut boot_widths) =
            (0usize, Vec::new(), 0usize, Vec::new());
        for &(i, c) in of_kind {
            let subject = cases[i].modified.subject;
            let factor = match given {
                Some((g, _)) => g.factor(change),
                None => {
                    let others = |v: &[(usize, CalibrationCase)]| -> Vec<CalibrationCase> {
                        v.iter()
                            .filter(|(j, _)| cases[*j].modified.subject != subject)
                            .map(|x| x.1)
                            .collect()
                    };
                    let (removals, parameters) = (others(&all[0]), others(&all[1]));
                    StructuralError::fit(&removals, &parameters, level, String::new())
                        .factor(change)
                }
            };
            boot_covered += usize::from(c.interval.0 <= c.truth && c.truth <= c.interval.1);
            boot_widths.push(c.interval.1 - c.interval.0);
            if let Some(b) = factor {
                let w = clamp(widen(b, c.estimate, c.interval, c.naive), range);
                covered += usize::from(w.0 <= c.truth && c.truth <= w.1);
                widths.push(w.1 - w.0);
                cases[i].structural_interval = Some(w);
            }
        }
        let share = |k: usize, n: usize| (n > 0).then(|| k as f64 / n as f64);
        let median = |v: &[f64]| (!v.is_empty()).then(|| summarise(v).median);
        experiments.push(StructuralExperiment {
            kind,
            cases: of_kind.len(),
            widened: widths.len(),
            coverage: share(covered, widths.len()),
            median_width: median(&widths),
            bootstrap_coverage: share(boot_covered, of_kind.len()),
            bootstrap_median_width: median(&boot_widths),
        });
    }
    StructuralReport {
        fitted,
        intervals_from: given.map_or("leave-one-machine-out".to_owned(), |(_, from)| {
            from.to_owned()
        }),
        experiments,
    }
}

/// Everything a reproduction found.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub seed: u64,
    pub quick: bool,
    /// The mission every run was simulated on.
    pub mission: pfsm_shared::trace::MissionKind,
    pub source: String,
    pub robots: usize,
    pub steps: u32,
    pub truth_runs: u32,
    pub screening_runs: u32,
    pub alpha: f64,
    /// How the intervals' resamples recomputed the model estimate (`linear` or `refit`).
    pub model_bootstrap: &'static str,
    /// `simulated` or `traces`: what the model knows of long visits besides the traces.
    pub world: &'static str,
    pub subjects: Vec<Subject>,
    /// The truth of each unmodified studied machine, from fresh runs (its own behaviour runs
    /// are the racing survivors' and may be optimistic).
    pub subject_truths: Vec<Summary>,
    pub cases: Vec<Case>,
    pub experiments: Vec<ExperimentResult>,
    /// The model's intervals with its structural error.
    pub structural: StructuralReport,
    pub seconds: f64,
}

/// A number with about four significant digits whatever its size or sign: errors and scores
/// of aggregation and grid exploration reach 10⁵ and beyond.
fn number(x: Option<f64>) -> String {
    match x {
        Some(v) if v.abs() >= 1e6 || (v != 0.0 && v.abs() < 0.001) => format!("{v:.3e}"),
        Some(v) if v.abs() >= 1000.0 => format!("{v:.0}"),
        Some(v) if v.abs() >= 100.0 => format!("{v:.1}"),
        Some(v) => format!("{v:.3}"),
        None => "–".to_owned(),
    }
}

impl Report {
    /// The result tables in Markdown.
    pub fn tables(&self) -> String {
        let mut s = String::new();
        for e in &self.experiments {
            let number_of = if e.kind == Kind::Pruning { 1 } else { 2 };
            let _ = writeln!(s, "### Experiment {number_of}: {}\n", e.kind.title());
            let _ = writeln!(
                s,
                "{} modified machines generated, {} compared, {} estimated by every estimator.\n",
                e.generated, e.studied, e.strict.blocks
            );
            for (title, c) in [
                (
                    "All compared machines (no estimate → the naive estimate's error)",
                    &e.fallback,
                ),
                ("Machines every estimator estimated", &e.strict),
                (
                    "All compared machines, the paper's convention (no estimate → 0)",
                    &e.paper,
                ),
            ] {
                let _ = writeln!(s, "{title}:\n");
                let _ = writeln!(
                    s,
                    "| estimator | estimated | median norm. SE | mean norm. SE | mean rank |"
                );
                let _ = writeln!(s, "|---|---|---|---|---|");
                for r in &c.rows {
                    let _ = writeln!(
                        s,
                        "| {} | {} | {} | {} | {} |",
                        r.estimator.column(),
                        r.defined,
                        number(r.median_error),
                        number(r.mean_error),
                        r.mean_rank
                            .map(|x| format!("{x:.2}"))
                            .unwrap_or_else(|| "–".into())
                    );
                }
                match &c.friedman {
                    Some(f) => {
                        let _ = writeln!(
                            s,
                            "\nFriedman over {} blocks: χ² = {:.3}, df = {}, p = {:.3e}{}.\n",
                            f.blocks,
                            f.chi_squared,
                            f.df,
                            f.p_value,
                            match (f.iman_davenport_f, f.iman_davenport_p) {
                                (Some(fv), Some(p)) => {
                                    format!("; Iman–Davenport F = {fv:.3}, p = {p:.3e}")
                                }
                                _ => String::new(),
                            }
                        );
                    }
                    None => {
                        let _ = writeln!(s, "\nFriedman: fewer than two blocks, no test.\n");
                    }
                }
            }
            let _ = writeln!(
                s,
                "Intervals (95% percentile bootstrap over the behaviour runs) and rank \
                 correlation with the truth over each machine's modifications:\n"
            );
            let _ = writeln!(
                s,
                "| estimator | intervals | coverage of the truth | machines | mean Spearman ρ |"
            );
            let _ = writeln!(s, "|---|---|---|---|---|");
            for (i, est) in Estimator::COMPARED.iter().enumerate() {
                let (n, cov) = e.coverage[i];
                let (m, rho) = e.spearman[i];
                let _ = writeln!(
                    s,
                    "| {} | {n} | {} | {m} | {} |",
                    est.column(),
                    cov.map(|c| format!("{:.1}%", 100.0 * c))
                        .unwrap_or_else(|| "–".into()),
                    rho.map(|r| format!("{r:.3}")).unwrap_or_else(|| "–".into())
                );
            }
            s.push('\n');
            if let Some(x) = self
                .structural
                .experiments
                .iter()
                .find(|x| x.kind == e.kind)
            {
                let pct = |c: Option<f64>| {
                    c.map(|c| format!("{:.1}%", 100.0 * c))
                        .unwrap_or_else(|| "–".into())
                };
                let _ = writeln!(
                    s,
                    "The model's intervals with its structural error (factor from {}; fitted on \
                     all of this reproduction's cases: {}):\n\n| intervals | cases | coverage of \
                     the truth | median width |\n|---|---|---|---|\n| bootstrap | {} | {} | {} |\n\
                     | with structural error | {} | {} | {} |\n",
                    self.structural.intervals_from,
                    self.structural.fitted.describe(change_of(e.kind)),
                    x.cases,
                    pct(x.bootstrap_coverage),
                    number(x.bootstrap_median_width),
                    x.widened,
                    pct(x.coverage),
                    number(x.median_width),
                );
            }
        }
        if !self.subject_truths.is_empty() {
            let _ = writeln!(
                s,
                "### The studied machines: behaviour runs and fresh runs\n\n| machine | behaviour runs | their mean | fresh runs | fresh mean |\n|---|---|---|---|---|"
            );
            for (sub, t) in self.subjects.iter().zip(&self.subject_truths) {
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.2} | {} | {:.2} |",
                    sub.index,
                    sub.scores.len(),
                    sub.mean_score(),
                    t.runs,
                    t.mean
                );
            }
            s.push('\n');
        }
        s
    }

    /// The plain-language summary: who won, and whether the paper's findings held.
    pub fn summary(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Reproduction of Pagnozzi & Birattari (2021) on {}, seed {}{}: {} machines ({}), {} robots, {} s runs, truth from {} runs per modified machine; {:.0} s.\n",
            self.mission,
            self.seed,
            if self.quick { ", quick mode (numbers not meaningful)" } else { "" },
            self.subjects.len(),
            self.source,
            self.robots,
            self.steps / 10,
            self.truth_runs,
            self.seconds
        );
        let _ = writeln!(
            s,
            "The model, DR and WDR learn long visits {}.\n",
            if self.world == "simulated" {
                "from the traces and from each behaviour run alone in the simulator (--world simulated): where the target keeps robots in a state far longer than the data did, the simulator's world, which here also makes the truths, stands in for the visits the traces lack"
            } else {
                "from the traces alone (--world traces)"
            }
        );
        for e in &self.experiments {
            let title = e.kind.title();
            if e.kind == Kind::Variation {
                let _ = writeln!(
                    s,
                    "{title}: {} of {} variations changed the score significantly after {} runs (two-sided Mann–Whitney U, α = {}) and were compared (the paper kept 20 of 80).",
                    e.studied, e.generated, self.screening_runs, self.alpha
                );
            }
            let _ = writeln!(
                s,
                "{title}: every estimator estimated {} of the {} compared machines.",
                e.strict.blocks, e.studied
            );
            for (view, c) in [
                ("all machines, naive where no estimate", &e.fallback),
                ("machines every estimator estimated", &e.strict),
                (
                    "all machines, 0 where no estimate (the paper's convention)",
                    &e.paper,
                ),
            ] {
                let Some(f) = &c.friedman else {
                    let _ = writeln!(s, "  {view}: too few machines for a Friedman test.");
                    continue;
                };
                let rank = |est: Estimator| {
                    c.rows
                        .iter()
                        .find(|r| r.estimator == est)
                        .and_then(|r| r.mean_rank)
                };
                let Some(top) = c
                    .rows
                    .iter()
                    .filter_map(|r| r.mean_rank)
                    .min_by(|a, b| a.total_cmp(b))
                else {
                    continue;
                };
                // Estimators tied at the best mean rank are all named.
                let best: Vec<Estimator> = c
                    .rows
                    .iter()
                    .filter(|r| r.mean_rank.is_some_and(|x| (x - top).abs() < 1e-9))
                    .map(|r| r.estimator)
                    .collect();
                let names: Vec<&str> = best.iter().map(|e| e.column()).collect();
                let mut line = format!(
                    "  {view}: {} {} the best mean rank ({top:.2}) over {} machines; the estimators differ {}significantly (Friedman p = {:.3e})",
                    names.join(" and "),
                    if best.len() == 1 { "has" } else { "share" },
                    f.blocks,
                    if f.p_value < 0.05 { "" } else { "not " },
                    f.p_value
                );
                if let Some(n) = rank(Estimator::Naive) {
                    for est in [Estimator::Wis, Estimator::Pwis] {
                        if let Some(a) = rank(est) {
                            let verdict = if a < n { "beats" } else { "does not beat" };
                            let _ = write!(
                                line,
                                "; {} {verdict} naive ({a:.2} vs {n:.2})",
                                est.column()
                            );
                        }
                    }
                }
                let paper_best = if e.kind == Kind::Pruning {
                    Estimator::Pwis
                } else {
                    Estimator::Wis
                };
                let held = best == [paper_best] && f.p_value < 0.05;
                let _ = writeln!(
                    s,
                    "{line}. The paper found {} best here, significantly: {}.",
                    paper_best.column(),
                    if held {
                        "this held"
                    } else {
                        "this did not hold"
                    }
                );
            }
            s.push('\n');
        }
        s.push_str(&self.advice());
        s
    }

    /// Which estimator a designer should trust, from this run's numbers: per experiment, the
    /// estimator with the best mean rank over all compared machines (naive standing in where an
    /// estimator has none), its median error against naive's and its intervals' coverage.
    fn advice(&self) -> String {
        let mut s = String::from("Which estimator to trust:\n");
        let mut winners = Vec::new();
        for e in &self.experiments {
            let c = &e.fallback;
            let Some(best) = c
                .rows
                .iter()
                .filter(|r| r.mean_rank.is_some())
                .min_by(|a, b| a.mean_rank.unwrap().total_cmp(&b.mean_rank.unwrap()))
            else {
                let _ = writeln!(s, "  {}: too few machines to say.", e.kind.title());
                continue;
            };
            let i = Estimator::COMPARED
                .iter()
                .position(|&x| x == best.estimator)
                .unwrap_or(0);
            let naive = &c.rows[0];
            let (n, cov) = e.coverage[i];
            let (_, rho) = e.spearman[i];
            let significant = c.friedman.as_ref().map(|f| f.p_value);
            let _ = writeln!(
                s,
                "  {}: {} — best mean rank {:.2} (naive {:.2}), median normalized SE {} vs naive's {}, \
                 estimates {} of {} machines, its 95% interval held the truth in {} of {} cases ({}), \
                 mean Spearman ρ {}; Friedman p = {}.",
                e.kind.title(),
                best.estimator.column(),
                best.mean_rank.unwrap_or(f64::NAN),
                naive.mean_rank.unwrap_or(f64::NAN),
                number(best.median_error),
                number(naive.median_error),
                best.defined,
                e.studied,
                cov.map(|c| (c * n as f64).round() as usize).unwrap_or(0),
                n,
                cov.map(|c| format!("{:.0}%", 100.0 * c)).unwrap_or_else(|| "–".into()),
                rho.map(|r| format!("{r:.2}")).unwrap_or_else(|| "–".into()),
                significant.map(|p| format!("{p:.2e}")).unwrap_or_else(|| "–".into())
            );
            let structural = self
                .structural
                .experiments
                .iter()
                .find(|x| x.kind == e.kind);
            if let (Estimator::Model, Some(x)) = (best.estimator, structural) {
                if let (Some(cov), Some(w)) = (x.coverage, x.median_width) {
                    let _ = writeln!(
                        s,
                        "    With its structural error ({}), the model's interval held the truth in \
                         {:.0}% of {} cases, median width {} (bootstrap alone: {}): read the \
                         estimate with that interval.",
                        self.structural.intervals_from,
                        100.0 * cov,
                        x.widened,
                        number(Some(w)),
                        number(x.bootstrap_median_width)
                    );
                }
            }
            winners.push(best.estimator);
        }
        if let Some(first) = winners.first() {
            if winners.iter().all(|w| w == first) {
                let _ = writeln!(
                    s,
                    "  Trust {} in both experiments on these numbers; where its interval is wide, \
                     simulate before deciding.",
                    first.column()
                );
            } else {
                let names: Vec<&str> = winners.iter().map(|w| w.column()).collect();
                let _ = writeln!(
                    s,
                    "  The best estimator depends on the change: {} (in experiment order).",
                    names.join(", then ")
                );
            }
        }
        s
    }

    /// The box-plot figure, like the paper's Figure 2: per experiment and estimator, the errors on
    /// the modified machines every estimator estimated (so all boxes describe the same machines),
    /// with the strict view's mean Friedman ranks.
    pub fn figure(&self) -> BoxPlot {
        let panels = self
            .experiments
            .iter()
            .map(|e| {
                let blocks: Vec<Vec<f64>> = self
                    .cases
                    .iter()
                    .filter(|c| c.modified.kind == e.kind && c.studied())
                    .filter_map(|c| c.errors.iter().copied().collect::<Option<Vec<f64>>>())
                    .collect();
                Panel {
                    title: format!(
                        "{}: {} of {} machines",
                        e.kind.title(),
                        e.strict.blocks,
                        e.studied
                    ),
                    groups: e
                        .strict
                        .rows
                        .iter()
                        .enumerate()
                        .map(|(i, r)| Group {
                            label: r.estimator.column().to_owned(),
                            values: blocks.iter().map(|b| b[i]).collect(),
                            note: r.mean_rank.map(|x| format!("rank {x:.2}")),
                        })
                        .collect(),
                }
            })
            .collect();
        BoxPlot {
            title: format!(
                "Normalized squared error of the estimated score, {}",
                self.mission
            ),
            y_label: "(truth - estimate)^2 / max(|truth|, resolution)".to_owned(),
            log_y: true,
            panels,
        }
    }

    fn cases_csv(&self) -> String {
        let mut header: Vec<String> = [
            "subject",
            "experiment",
            "modification",
            "kept",
            "screening_p",
            "truth_mean",
            "truth_sd",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for e in Estimator::COMPARED {
            for suffix in ["", "_error", "_ess", "_lo", "_hi"] {
                header.push(format!("{}{suffix}", e.column()));
            }
        }
        header.push("Model_structural_lo".into());
        header.push("Model_structural_hi".into());
        header.push("stretch_state".into());
        header.push("stretch".into());
        header.push("machine".into());
        let mut csv = CsvText::new(&header);
        let text = |x: Option<f64>| x.map(|v| v.to_string()).unwrap_or_default();
        for c in &self.cases {
            let m = &c.modified;
            let (kept, p) = match &c.screening {
                Some(sc) => (sc.kept.to_string(), text(sc.p_value)),
                None => (String::new(), String::new()),
            };
            let mut row = vec![
                m.subject.to_string(),
                m.kind.name().to_string(),
                m.label.clone(),
                kept,
                p,
                text(c.truth.map(|t| t.mean)),
                text(c.truth.map(|t| t.sd)),
            ];
            for (est, err) in c.estimates.iter().zip(&c.errors) {
                row.push(text(est.score.as_ref().ok().copied()));
                row.push(text(*err));
                row.push(text(est.effective_sample_size));
                row.push(text(est.interval.map(|i| i.0)));
                row.push(text(est.interval.map(|i| i.1)));
            }
            row.push(text(c.structural_interval.map(|i| i.0)));
            row.push(text(c.structural_interval.map(|i| i.1)));
            row.push(c.stretch.map(|s| s.state.to_string()).unwrap_or_default());
            row.push(text(c.stretch.map(|s| s.factor)));
            row.push(m.machine.to_string());
            csv.row(&row);
        }
        csv.into_string()
    }

    fn subjects_csv(&self) -> String {
        let mut csv = CsvText::new([
            "subject",
            "origin",
            "runs",
            "mean_score",
            "fresh_mean",
            "active_states",
            "time_share",
            "machine",
        ]);
        for (i, sub) in self.subjects.iter().enumerate() {
            let share: Vec<String> = sub.time_share.iter().map(|x| format!("{x:.4}")).collect();
            csv.row([
                sub.index.to_string(),
                sub.origin.clone(),
                sub.scores.len().to_string(),
                sub.mean_score().to_string(),
                self.subject_truths
                    .get(i)
                    .map(|t| t.mean.to_string())
                    .unwrap_or_default(),
                sub.active_states.to_string(),
                share.join(" "),
                sub.machine.to_string(),
            ]);
        }
        csv.into_string()
    }

    /// Writes every output into `dir`; returns the files written.
    pub fn write(&self, dir: &Path) -> Result<Vec<PathBuf>, ReproduceError> {
        let mut written = Vec::new();
        let mut put = |name: &str, bytes: &[u8]| -> Result<(), ReproduceError> {
            let path = dir.join(name);
            if let Err(source) = std::fs::write(&path, bytes) {
                return Err(ReproduceError::Write { path, source });
            }
            written.push(path);
            Ok(())
        };
        put(
            "results.json",
            (serde_json::to_string_pretty(self)? + "\n").as_bytes(),
        )?;
        put("cases.csv", self.cases_csv().as_bytes())?;
        put(
            "structural-error.json",
            (serde_json::to_string_pretty(&self.structural.fitted)? + "\n").as_bytes(),
        )?;
        put("machines.csv", self.subjects_csv().as_bytes())?;
        put("tables.md", self.tables().as_bytes())?;
        put("summary.txt", self.summary().as_bytes())?;
        let figure = self.figure();
        put("figure.svg", figure.to_svg()?.as_bytes())?;
        put("figure.png", &figure.to_png()?)?;
        Ok(written)
    }
}
