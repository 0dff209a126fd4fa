//! The analyzer of Pagnozzi & Birattari's code base (Fed984/AutoMoDeFSMAnalysis, commit
//! 1875adb), ported operation for operation so that it prints the script's numbers: its
//! parameter-change (`-pa`) and state-removal (`-ds`) estimates, WIS, OIS and their
//! proportional forms.
//!
//! It is deliberately not the project's estimator: only recorded firings enter the weights,
//! probabilities are "reach the next state" with pre-emption ignored, the removal weight uses
//! the logged `<p>` and `--a`, sums divide by every state, denominators run over every episode,
//! a zero behaviour probability is replaced by 1. `docs/automode-import.md` lists the quirks.

mod machine;
mod wide;

pub use machine::{AnalyzerMachine, OutOfRange};
pub use wide::Wide;

use std::fmt;

use pfsm_shared::{firing_probability, Ground, Machine};

use crate::episode::Dataset;
use crate::import::automode::Log;

/// One episode as the script records it: lists that start with state 0 and grow by one entry
/// per recorded firing, and the ticks spent in each state.
#[derive(Clone, Debug, PartialEq)]
pub struct Episode {
    /// States entered (the first is 0).
    pub states: Vec<usize>,
    /// The printed transition index of each firing (0 first).
    pub transitions: Vec<usize>,
    /// The printed `<p>` of each firing (1 first).
    pub probabilities: Vec<f64>,
    /// The printed `--a` of each firing (1 first).
    pub actives: Vec<f64>,
    pub neighbours: Vec<f64>,
    pub ground: Vec<f64>,
    /// Ticks per state, counted by the state printed on each line (after the tick's transition).
    pub time_in: Vec<u32>,
}

impl Episode {
    fn new(states: usize) -> Episode {
        Episode {
            states: vec![0],
            transitions: vec![0],
            probabilities: vec![1.0],
            actives: vec![1.0],
            neighbours: vec![0.0],
            ground: vec![0.0],
            time_in: vec![0; states],
        }
    }

    fn fire(&mut self, to: usize, k: usize, p: f64, a: u8, n: u8, g: Ground) {
        self.states.push(to);
        self.transitions.push(k);
        self.probabilities.push(p);
        self.actives.push(f64::from(a));
        self.neighbours.push(f64::from(n));
        self.ground.push(ground_value(g));
    }
}

/// The reference model's ground value of a class.
fn ground_value(g: Ground) -> f64 {
    match g {
        Ground::Black => 0.0,
        Ground::Gray => 0.5,
        Ground::White => 1.0,
    }
}

/// One run ("experiment"): its score, episodes, length and first visits.
#[derive(Clone, Debug, PartialEq)]
pub struct Experiment {
    pub score: f64,
    pub episodes: Vec<Episode>,
    /// T: the last tick + 1.
    pub ticks: u32,
    /// Robots that were ever in each state.
    pub visits: Vec<u32>,
}

impl Experiment {
    fn robots(&self) -> f64 {
        self.episodes.len() as f64
    }

    fn per_robot_reward(&self) -> f64 {
        self.score / self.robots()
    }

    /// `calculate_vpi_for_experiment`.
    fn values(&self) -> Vec<f64> {
        let r = self.per_robot_reward();
        self.visits
            .iter()
            .map(|&c| (f64::from(c) * r) / self.robots())
            .collect()
    }

    /// `calculate_proportional_vpi_for_experiment`.
    fn proportional_values(&self) -> Vec<f64> {
        let r = self.per_robot_reward();
        let mut v = vec![0.0; self.visits.len()];
        for e in &self.episodes {
            for (s, &k) in e.time_in.iter().enumerate() {
                v[s] += f64::from(k) / f64::from(self.ticks) * r;
            }
        }
        v
    }
}

/// The traces as the script reads them.
#[derive(Clone, Debug, PartialEq)]
pub struct History {
    pub states: usize,
    pub experiments: Vec<Experiment>,
}

impl History {
    /// From parsed AutoMoDe text (logs that passed [`Log::check`]): every printed field as
    /// printed.
    pub fn from_logs(logs: &[Log], states: usize) -> History {
        let mut experiments = Vec::new();
        for run in logs.iter().flat_map(|l| &l.runs) {
            let mut visits = vec![0; states];
            let mut episodes = Vec::new();
            for block in &run.robots {
                let mut e = Episode::new(states);
                let mut seen = vec![false; states];
                for tick in &block.ticks {
                    let s = tick.state as usize;
                    if s >= states {
                        // Not in the machine: `Log::check` refuses such a log.
                        continue;
                    }
                    e.time_in[s] += 1;
                    if !seen[s] {
                        seen[s] = true;
                        visits[s] += 1;
                    }
                    if let Some(c) = tick.firing {
                        e.fire(
                            s,
                            c.index as usize,
                            c.probability,
                            c.true_conditions,
                            tick.neighbours,
                            tick.ground,
                        );
                    }
                }
                episodes.push(e);
            }
            experiments.push(Experiment {
                score: run.score,
                ticks: run.ticks() as u32,
                episodes,
                visits,
            });
        }
        History {
            states,
            experiments,
        }
    }

    /// From the project's episodes. The dumps do not hold AutoMoDe's `<p>` and `--a`: `<p>` is
    /// recomputed as the fired condition's probability under the behaviour machine (what
    /// AutoMoDe prints) and `--a` is taken as 1 (exactly one condition true), which is what the
    /// removal weight would read from a trace where no two conditions were true at once.
    pub fn from_dataset(data: &Dataset) -> History {
        let states = data.machine.len();
        let mut experiments: Vec<Experiment> = Vec::new();
        let mut current: Option<u32> = None;
        for ep in &data.episodes {
            if current != Some(ep.run) {
                current = Some(ep.run);
                experiments.push(Experiment {
                    score: ep.score,
                    episodes: Vec::new(),
                    ticks: ep.steps.len() as u32,
                    visits: vec![0; states],
                });
            }
            let x = experiments.last_mut().expect("pushed above");
            let mut e = Episode::new(states);
            let mut seen = vec![false; states];
            for step in &ep.steps {
                let state = &data.machine.states()[step.state as usize];
                let after = match step.fired {
                    Some(k) => state.transitions[k as usize].destination as usize,
                    None => step.state as usize,
                };
                e.time_in[after] += 1;
                if !seen[after] {
                    seen[after] = true;
                    x.visits[after] += 1;
                }
                if let Some(k) = step.fired {
                    let p = firing_probability(
                        &state.transitions[k as usize].condition,
                        step.observation,
                    );
                    let o = step.observation;
                    e.fire(after, k as usize, p, 1, o.neighbours, o.ground);
                }
            }
            x.ticks = x.ticks.max(ep.steps.len() as u32);
            x.episodes.push(e);
        }
        History {
            states,
            experiments,
        }
    }

    pub fn episodes(&self) -> usize {
        self.experiments.iter().map(|x| x.episodes.len()).sum()
    }

    /// The first-visit state values and their proportional form (`compute_state_values`).
    pub fn state_values(&self) -> (Vec<f64>, Vec<f64>) {
        let mut v = vec![0.0; self.states];
        let mut vp = vec![0.0; self.states];
        for x in &self.experiments {
            for (s, (a, b)) in x
                .values()
                .into_iter()
                .zip(x.proportional_values())
                .enumerate()
            {
                v[s] += a;
                vp[s] += b;
            }
        }
        let runs = self.experiments.len() as f64;
        let eps = self.episodes() as f64;
        (
            v.into_iter().map(|a| a / runs).collect(),
            vp.into_iter().map(|b| b / eps).collect(),
        )
    }
}

/// What the script prints for one modification.
#[derive(Clone, Debug, PartialEq)]
pub struct AnalyzerEstimate {
    /// "Average performance of the original FSM": vpi[0] · episodes / runs.
    pub original: f64,
    pub wis: f64,
    pub ois: f64,
    /// "WIS … with the proportional reward".
    pub pwis: f64,
    /// "OIS … with the proportional reward".
    pub pois: f64,
    /// Behaviour state values (first visit) and proportional ones.
    pub values: Vec<f64>,
    pub proportional_values: Vec<f64>,
    /// Per-state values under the target.
    pub wis_states: Vec<f64>,
    pub ois_states: Vec<f64>,
    pub pwis_states: Vec<f64>,
    pub pois_states: Vec<f64>,
    /// "Number of episodes contributing to the analysis".
    pub useful: usize,
    pub episodes: usize,
}

impl AnalyzerEstimate {
    /// The four estimates by name: `analyzer-wis`, `analyzer-ois`, `analyzer-pwis`,
    /// `analyzer-pois`.
    pub fn named(&self) -> [(&'static str, f64); 4] {
        [
            ("analyzer-wis", self.wis),
            ("analyzer-ois", self.ois),
            ("analyzer-pwis", self.pwis),
            ("analyzer-pois", self.pois),
        ]
    }
}

/// Why the script gives no number.
#[derive(Clone, Debug, PartialEq)]
pub enum AnalyzerError {
    /// The target is neither the behaviour with other parameters nor with one state removed.
    NotComparable(String),
    /// The script would stop with an error (an index out of range in its indirect-path search).
    ScriptFails(String),
    NoEpisodes,
}

impl fmt::Display for AnalyzerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AnalyzerError::NotComparable(why) => write!(f, "the analyzer cannot compare: {why}"),
            AnalyzerError::ScriptFails(why) => write!(f, "the analyzer script fails: {why}"),
            AnalyzerError::NoEpisodes => write!(f, "no episodes"),
        }
    }
}

impl std::error::Error for AnalyzerError {}

fn fails(e: OutOfRange) -> AnalyzerError {
    AnalyzerError::ScriptFails(format!(
        "its indirect-path search indexes state {}, which does not exist",
        e.state
    ))
}

/// Whether `target` is `behaviour` with other parameters only (`-pa` compares such machines).
pub fn same_structure(behaviour: &Machine, target: &Machine) -> bool {
    behaviour.len() == target.len()
        && behaviour
            .states()
            .iter()
            .zip(target.states())
            .all(|(a, b)| {
                a.behaviour.id() == b.behaviour.id()
                    && a.transitions.len() == b.transitions.len()
                    && a.transitions.iter().zip(&b.transitions).all(|(x, y)| {
                        x.destination == y.destination && x.condition.id() == y.condition.id()
                    })
            })
}

/// `-pa --newfsm-config target`: per episode ρ = Π π/μ over its recorded firings, with
/// μ, π the reach probabilities of the two machines (a firing where they are equal is skipped).
pub fn parameter_change(
    history: &History,
    behaviour: &Machine,
    target: &Machine,
) -> Result<AnalyzerEstimate, AnalyzerError> {
    if !same_structure(behaviour, target) {
        return Err(AnalyzerError::NotComparable(
            "a parameter change needs the same states and transitions".into(),
        ));
    }
    if history.episodes() == 0 {
        return Err(AnalyzerError::NoEpisodes);
    }
    let n = history.states;
    let mut old = AnalyzerMachine::new(behaviour);
    let mut new = AnalyzerMachine::new(target);
    let mut wis = vec![Wide::ZERO; n];
    let mut den = vec![Wide::ZERO; n];
    let mut pwis = vec![Wide::ZERO; n];
    let mut useful = 0;
    for x in &history.experiments {
        let r = x.per_robot_reward();
        let mut xw = vec![Wide::ZERO; n];
        let mut xd = vec![Wide::ZERO; n];
        let mut xp = vec![Wide::ZERO; n];
        for e in &x.episodes {
            let mut rho = Wide::from_f64(1.0);
            let mut first = vec![false; n];
            for (idx, &state) in e.states.iter().enumerate() {
                first[state] = true;
                let (mut mu, mut pi) = (1.0, 1.0);
                if idx > 0 {
                    let prev = e.states[idx - 1];
                    let (nb, g) = (e.neighbours[idx], e.ground[idx]);
                    mu = old.reach(prev, state, nb, g).map_err(fails)?;
                    pi = new.reach(prev, state, nb, g).map_err(fails)?;
                }
                if mu != pi {
                    rho = rho * Wide::from_f64(pi) / Wide::from_f64(mu);
                }
            }
            for s in 0..n {
                if first[s] {
                    let share = f64::from(e.time_in[s]) / f64::from(x.ticks) * r;
                    xp[s] = xp[s] + rho * Wide::from_f64(share);
                    xw[s] = xw[s] + rho * Wide::from_f64(r);
                }
                xd[s] = xd[s] + rho;
            }
            useful += 1;
        }
        for s in 0..n {
            wis[s] = wis[s] + xw[s];
            den[s] = den[s] + xd[s];
            pwis[s] = pwis[s] + xp[s];
        }
    }
    let eps = history.episodes() as f64;
    let runs = history.experiments.len() as f64;
    let (values, proportional_values) = history.state_values();
    let mut ois_states = Vec::with_capacity(n);
    let mut pois_states = Vec::with_capacity(n);
    let mut wis_states = Vec::with_capacity(n);
    let mut pwis_states = Vec::with_capacity(n);
    for s in 0..n {
        ois_states.push((wis[s] / Wide::from_f64(eps)).to_f64());
        pois_states.push((pwis[s] / Wide::from_f64(eps)).to_f64());
        let d = if den[s].is_zero() {
            Wide::from_f64(1.0)
        } else {
            den[s]
        };
        wis_states.push((wis[s] / d).to_f64());
        pwis_states.push((pwis[s] / d).to_f64());
    }
    let original = values[0] * (eps / runs);
    let mut wis_total = 0.0;
    let mut ois_total = 0.0;
    for s in 0..n {
        if values[s] != 0.0 {
            wis_total += original * (wis_states[s] / values[s]);
        }
        let c = if values[s] != 0.0 {
            ois_states[s] / values[s]
        } else {
            1.0
        };
        ois_total += original * c;
    }
    Ok(AnalyzerEstimate {
        original,
        wis: wis_total / n as f64,
        ois: ois_total / n as f64,
        pwis: pwis_states.iter().sum::<f64>() * (eps / runs),
        pois: pois_states.iter().sum::<f64>() * (eps / runs),
        values,
        proportional_values,
        wis_states,
        ois_states,
        pwis_states,
        pois_states,
        useful,
        episodes: history.episodes(),
    })
}

/// Which of the script's two removal passes: they differ in one division.
#[derive(Clone, Copy, PartialEq)]
enum Pass {
    /// `calculate_proportional_weighted_is`.
    Proportional,
    /// `calculate_weighted_is`: the skip probability is divided by the firing's `--a`.
    Plain,
}

/// One removal pass over an experiment: per-state numerators and denominators, and the
/// episodes with π > 0.
fn removal_pass(
    x: &Experiment,
    removed: usize,
    target: &mut AnalyzerMachine,
    pass: Pass,
    states: usize,
) -> Result<(Vec<f64>, Vec<f64>, usize), AnalyzerError> {
    let r = x.per_robot_reward();
    let mut acc = vec![0.0; states];
    let mut acc_is = vec![0.0; states];
    let mut useful = 0;
    for e in &x.episodes {
        let (mut mu, mut pi) = (1.0f64, 1.0f64);
        let mut first = vec![false; states];
        let p = &e.probabilities;
        let a = &e.actives;
        for (idx, &state) in e.states.iter().enumerate() {
            first[state] = true;
            if state == removed {
                let mut next_b = 1.0;
                let mut next_new = 1.0;
                if idx + 1 < p.len() {
                    let after = e.states[idx + 1];
                    next_b = p[idx + 1] / a[idx + 1];
                    if idx > 0 {
                        let before = e.states[idx - 1];
                        let reach = target
                            .reach(before, after, e.neighbours[idx], e.ground[idx])
                            .map_err(fails)?;
                        next_new = match pass {
                            Pass::Plain => reach / a[idx],
                            Pass::Proportional => reach,
                        };
                    }
                }
                let current_b = p[idx] / a[idx];
                mu *= current_b * next_b;
                pi *= next_new;
            } else if idx > 1 {
                let before = e.states[idx - 1];
                if !target.is_active(before, e.transitions[idx]) {
                    let current = p[idx] / a[idx];
                    let reach = target
                        .reach(before, state, e.neighbours[idx], e.ground[idx])
                        .map_err(fails)?;
                    mu *= current;
                    pi *= reach;
                }
            }
        }
        if mu == 0.0 {
            mu = 1.0;
        }
        let ratio = pi / mu;
        for s in 0..states {
            if s != removed && first[s] {
                acc[s] += match pass {
                    Pass::Plain => ratio * r,
                    Pass::Proportional => {
                        ratio * (f64::from(e.time_in[s]) / f64::from(x.ticks) * r)
                    }
                };
            }
            acc_is[s] += ratio;
        }
        if pi > 0.0 {
            useful += 1;
        }
    }
    Ok((acc, acc_is, useful))
}

/// `-ds removed`: a visit to the removed state costs μ the logged probabilities of entering
/// and leaving it, and gives π the probability of skipping it; a firing of a deactivated
/// transition costs μ its logged probability and gives π the reach probability without it.
pub fn state_removal(
    history: &History,
    behaviour: &Machine,
    removed: usize,
) -> Result<AnalyzerEstimate, AnalyzerError> {
    let n = history.states;
    if removed >= n || n < 2 {
        return Err(AnalyzerError::NotComparable(format!(
            "state {removed} cannot be removed from a machine of {n} states"
        )));
    }
    if history.episodes() == 0 {
        return Err(AnalyzerError::NoEpisodes);
    }
    let mut target = AnalyzerMachine::new(behaviour).without(removed);
    let mut wis = vec![0.0; n];
    let mut den = vec![0.0; n];
    let mut pwis = vec![0.0; n];
    let mut pden = vec![0.0; n];
    let mut useful = 0;
    for x in &history.experiments {
        // The script's order: the proportional pass, then the plain one, sharing the guard.
        let (pa, pd, _) = removal_pass(x, removed, &mut target, Pass::Proportional, n)?;
        let (wa, wd, u) = removal_pass(x, removed, &mut target, Pass::Plain, n)?;
        useful += u;
        for s in 0..n {
            wis[s] += wa[s];
            den[s] += wd[s];
            pwis[s] += pa[s];
            pden[s] += pd[s];
        }
    }
    let eps = history.episodes() as f64;
    let runs = history.experiments.len() as f64;
    let (values, proportional_values) = history.state_values();
    let ois_states: Vec<f64> = wis.iter().map(|w| w / eps).collect();
    let pois_states: Vec<f64> = pwis.iter().map(|w| w / eps).collect();
    let one_if_zero = |d: f64| if d == 0.0 { 1.0 } else { d };
    let wis_states: Vec<f64> = (0..n).map(|s| wis[s] / one_if_zero(den[s])).collect();
    let pwis_states: Vec<f64> = (0..n).map(|s| pwis[s] / one_if_zero(pden[s])).collect();
    let original = values[0] * (eps / runs);
    let mut wis_total = 0.0;
    let mut ois_total = 0.0;
    for s in (0..n).filter(|&s| s != removed) {
        let ratio = |v: f64| if values[s] != 0.0 { v / values[s] } else { 1.0 };
        wis_total += original * ratio(wis_states[s]);
        ois_total += original * ratio(ois_states[s]);
    }
    Ok(AnalyzerEstimate {
        original,
        wis: wis_total / (n - 1) as f64,
        ois: ois_total / (n - 1) as f64,
        pwis: pwis_states.iter().sum::<f64>() * (eps / runs),
        pois: pois_states.iter().sum::<f64>() * (eps / runs),
        values,
        proportional_values,
        wis_states,
        ois_states,
        pwis_states,
        pois_states,
        useful,
        episodes: history.episodes(),
    })
}

/// Which of the script's modes a target is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// `-pa`: same states and transitions, other parameters.
    ParameterChange,
    /// `-ds K`: the behaviour without state K, nothing else changed.
    StateRemoval(u8),
}

impl fmt::Display for Mode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Mode::ParameterChange => write!(f, "parameter change (-pa)"),
            Mode::StateRemoval(k) => write!(f, "removal of state {k} (-ds {k})"),
        }
    }
}

/// The script's estimate of `target` (the behaviour without state `removed`, or with other
/// parameters) from the data set's episodes.
pub fn estimate_target(
    data: &Dataset,
    target: &Machine,
    removed: Option<u8>,
) -> Result<(Mode, AnalyzerEstimate), AnalyzerError> {
    estimate_history(&History::from_dataset(data), &data.machine, target, removed)
}

/// [`estimate_target`] on a history built once ([`History::from_dataset`]) for many targets.
pub fn estimate_history(
    history: &History,
    behaviour: &Machine,
    target: &Machine,
    removed: Option<u8>,
) -> Result<(Mode, AnalyzerEstimate), AnalyzerError> {
    match removed {
        Some(k) => {
            let plain = behaviour.without_state(k as usize).ok();
            if plain.as_ref() != Some(target) {
                return Err(AnalyzerError::NotComparable(
                    "it removes a state or changes parameters, not both".into(),
                ));
            }
            let e = state_removal(history, behaviour, k as usize)?;
            Ok((Mode::StateRemoval(k), e))
        }
        None => {
            let e = parameter_change(history, behaviour, target)?;
            Ok((Mode::ParameterChange, e))
        }
    }
}
