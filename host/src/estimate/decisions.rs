//! Per-decision estimators over per-step rewards: PDIS, CWPDIS, and the doubly robust DR and WDR
//! with the model's V and Q as control variates.
//!
//! Notation (one episode = one robot): w_t = Π_{u ≤ t} π(a_u|x_u) / b(a_u|x_u), w_{−1} = 1; e_t
//! the reward seen at step t (it depends only on actions before t, so it is weighed by w_{t−1});
//! V^τ, Q^τ the model's values with τ = L − t steps to go.
//! - PDIS = (1/n) Σ_i Σ_t w_{t−1} e_t;  CWPDIS = Σ_t Σ_i w_{t−1} e_t / Σ_i w_{t−1};
//! - DR = (1/n) Σ_i Σ_t [w_{t−1} (e_t + V(x_t)) − w_t Q(x_t, a_t)] (Jiang & Li 2016);
//! - WDR: the same with w_t / n replaced by w_t / Σ_i w_t (Thomas & Brunskill 2016).
//!
//! A reward earned before the first step the target forbids keeps its weight, so a removal is
//! estimated from everything the robots did until they would have entered the removed state;
//! after that, DR and WDR continue with the model's value. Where no episode has weight left at
//! some step, CWPDIS and WDR have nothing to normalise: those steps add nothing (for CWPDIS
//! that truncates the estimate — it is biased low there — and WDR keeps the model's value).
//!
//! An episode shorter than the longest (a robot excluded part-way) earns nothing after its end
//! and keeps its last weight in the normalisers, as if absorbed.
//!
//! Weights are products over 1,200 steps: they are kept relative to the largest weight at each
//! step, e^(ln w_t − m_t), so nothing under- or overflows; the per-step scales e^{m_t} come back
//! only where an estimate is not normalised (PDIS, DR), and an overflow there makes the
//! estimate undefined rather than infinite.

use pfsm_shared::{Action, Machine, Observation, TransitionDistribution, MAX_TRANSITIONS};

use super::model::{slot, ObservationModel, Plan, Values, ValuesAt};
use super::target::Target;

/// One logged step, as the per-decision estimators need it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecisionStep {
    /// The (context, action) key of the step in the condensed evidence.
    pub key: u32,
    pub state: u8,
    pub entering: bool,
    /// The detector's memory after this step's floor.
    pub memory: u8,
    /// The age class of this step's floor class.
    pub age: u8,
    pub observation: Observation,
    /// The logged action: 0 = stay, k + 1 = transition k.
    pub action: u8,
}

impl DecisionStep {
    /// A slot's content before its step is written.
    pub const EMPTY: DecisionStep = DecisionStep {
        key: 0,
        state: 0,
        entering: false,
        memory: 0,
        age: 0,
        observation: Observation {
            ground: pfsm_shared::Ground::White,
            neighbours: 0,
        },
        action: 0,
    };
}

/// The steps of every episode, with their rewards, in step order.
///
/// Step t of every episode still running at t sits at `steps[offsets[t]..offsets[t + 1]]`, in
/// episode order, and the episodes are ordered longest first, so the i-th of them is episode i.
/// The estimators go through the steps in this order: all robots at one step read the model's
/// values at the same few steps to go, which then sit together in cache.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DecisionData {
    pub steps: Vec<DecisionStep>,
    /// Where each step t begins in `steps` (t = 0..=horizon).
    pub offsets: Vec<usize>,
    /// Longest first; per episode its length and its run's index.
    pub episodes: Vec<DecisionEpisode>,
    /// Every reward event: (index into `steps`, amount), by index.
    pub rewards: Vec<(u32, f64)>,
    /// Number of runs (episodes refer to them by index).
    pub runs: usize,
    /// The longest episode.
    pub horizon: usize,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecisionEpisode {
    pub len: usize,
    pub run: usize,
}

/// One episode's steps in time order, with its rewards (step, amount), as [`DecisionData::new`]
/// takes them.
pub struct EpisodeSteps<'a> {
    pub run: usize,
    pub steps: &'a [DecisionStep],
    pub rewards: &'a [(u32, f64)],
}

/// Where each step of each episode goes in [`DecisionData`]'s step order, worked out from the
/// episodes' lengths alone, so that the steps can be written straight into place.
#[derive(Clone, Debug)]
pub struct StepOrder {
    /// Per episode (data-set order), its place in the longest-first order.
    rank: Vec<usize>,
    /// Per place, the episode's length.
    lengths: Vec<usize>,
    offsets: Vec<usize>,
}

impl StepOrder {
    /// The order of episodes of lengths `lengths` (data-set order).
    pub fn new(lengths: &[usize]) -> StepOrder {
        let mut by_length: Vec<usize> = (0..lengths.len()).collect();
        // Longest first; a stable sort keeps the data set's order among equals.
        by_length.sort_by_key(|&e| std::cmp::Reverse(lengths[e]));
        let mut rank = vec![0; lengths.len()];
        for (place, &e) in by_length.iter().enumerate() {
            rank[e] = place;
        }
        let sorted: Vec<usize> = by_length.iter().map(|&e| lengths[e]).collect();
        let horizon = sorted.first().copied().unwrap_or(0);
        let mut offsets = Vec::with_capacity(horizon + 1);
        let mut total = 0;
        let mut running = sorted.len();
        for t in 0..horizon {
            while running > 0 && sorted[running - 1] <= t {
                running -= 1;
            }
            offsets.push(total);
            total += running;
        }
        offsets.push(total);
        StepOrder {
            rank,
            lengths: sorted,
            offsets,
        }
    }

    /// The index of step t of episode `e` (data-set order).
    #[inline]
    pub fn index(&self, e: usize, t: usize) -> usize {
        self.offsets[t] + self.rank[e]
    }

    /// Every step's slot, filled with `fill` until written.
    pub fn slots(&self, fill: DecisionStep) -> Vec<DecisionStep> {
        vec![fill; self.offsets.last().copied().unwrap_or(0)]
    }

    /// The data from `steps` (every slot written) and the episodes' runs and rewards (step,
    /// amount), both in data-set order.
    pub fn data(
        self,
        runs: usize,
        steps: Vec<DecisionStep>,
        episodes: impl Iterator<Item = (usize, Vec<(u32, f64)>)>,
    ) -> DecisionData {
        let mut order = vec![DecisionEpisode { len: 0, run: 0 }; self.rank.len()];
        let mut rewards = Vec::new();
        for (e, (run, events)) in episodes.enumerate() {
            let place = self.rank[e];
            let len = self.lengths[place];
            order[place] = DecisionEpisode { len, run };
            rewards.extend(
                events
                    .into_iter()
                    .filter(|&(t, _)| (t as usize) < len)
                    .map(|(t, r)| (self.index(e, t as usize) as u32, r)),
            );
        }
        rewards.sort_by_key(|&(at, _)| at);
        DecisionData {
            steps,
            horizon: self.offsets.len() - 1,
            offsets: self.offsets,
            episodes: order,
            rewards,
            runs,
        }
    }
}

impl DecisionData {
    /// The data of `episodes` (any order), `runs` runs.
    pub fn new(runs: usize, episodes: Vec<EpisodeSteps<'_>>) -> DecisionData {
        let lengths: Vec<usize> = episodes.iter().map(|e| e.steps.len()).collect();
        let order = StepOrder::new(&lengths);
        let mut steps = order.slots(DecisionStep::EMPTY);
        for (e, episode) in episodes.iter().enumerate() {
            for (t, &step) in episode.steps.iter().enumerate() {
                steps[order.index(e, t)] = step;
            }
        }
        order.data(
            runs,
            steps,
            episodes.iter().map(|e| (e.run, e.rewards.to_vec())),
        )
    }

    /// The steps at time t of the episodes still running then (the i-th is episode i's).
    #[inline]
    pub fn at(&self, t: usize) -> &[DecisionStep] {
        &self.steps[self.offsets[t]..self.offsets[t + 1]]
    }

    /// Episode `i`'s first step.
    pub fn first_step(&self, i: usize) -> Option<&DecisionStep> {
        self.at_checked(0).and_then(|s| s.get(i))
    }

    fn at_checked(&self, t: usize) -> Option<&[DecisionStep]> {
        let (a, b) = (*self.offsets.get(t)?, *self.offsets.get(t + 1)?);
        self.steps.get(a..b)
    }
}

/// Per run and step, the sums the estimators are made of (relative to the step's scale).
#[derive(Clone, Debug, PartialEq)]
pub struct DecisionSums {
    runs: usize,
    horizon: usize,
    /// m_{t−1} for t = 0..=horizon (m_{−1} = 0); −∞ where no episode has weight.
    scale: Vec<f64>,
    /// e^{scale} (0 where −∞).
    exp_scale: Vec<f64>,
    /// [t][run]: Σ w_{t−1}(e_t + V(x_t)), Σ w_t Q(x_t, a_t), Σ w_t, Σ w_{t−1} e_t.
    cells: Vec<Cell>,
    /// Episodes per run.
    episodes: Vec<f64>,
}

/// The sums of one run at one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Cell {
    a: f64,
    b: f64,
    s: f64,
    p: f64,
}

/// What the model contributes to the doubly robust estimators: values for the target, or none
/// (then V = Q = 0 and DR is PDIS).
pub struct ControlVariates<'a> {
    pub model: &'a ObservationModel,
    pub plan: &'a Plan,
    pub values: &'a Values,
    pub machine: &'a Machine,
    /// Multiplies the model's values into reward units.
    pub scale: f64,
}

/// The four per-decision estimates of one sample, per robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecisionEstimates {
    pub pdis: Option<f64>,
    pub cwpdis: Option<f64>,
    pub dr: Option<f64>,
    pub wdr: Option<f64>,
}

impl DecisionData {
    /// Sums under `target` with per-key log ratios `ratio` (ln π − ln b; −∞ where π = 0).
    pub fn sums(
        &self,
        target: &Target,
        ratio: &[f64],
        control: Option<&ControlVariates<'_>>,
    ) -> DecisionSums {
        let horizon = self.horizon;
        let runs = self.runs;
        // m_{t−1} for t = 0..=horizon, filled in step by step: the largest log weight at each
        // step, found just before the step's sums (while its steps are in cache).
        let mut scale = Vec::with_capacity(horizon + 1);
        scale.push(0.0);
        let mut lw = vec![0.0; self.episodes.len()];
        let linear: Vec<f64> = ratio.iter().map(|r| r.exp()).collect();

        let mut cells = vec![Cell::default(); runs * horizon];
        let mut episodes = vec![0.0; runs];
        for e in &self.episodes {
            episodes[e.run] += 1.0;
        }
        // How each key's steps read the model, worked out at its first step after t = 0; the
        // rows of each, where it has them.
        let mut plans: Vec<Option<StepPlan>> = vec![None; ratio.len()];
        let mut fast = vec![Rows::UNKNOWN; ratio.len()];
        // w_{t−1} of each episode, relative to m_{t−1}; w_{−1} = 1 = e^{m_{−1}}.
        let mut before = vec![1.0; self.episodes.len()];
        let mut rewards = self.rewards.iter().copied().peekable();
        let mut next_reward = rewards.peek().map_or(usize::MAX, |r| r.0 as usize);
        for t in 0..horizon {
            let first = self.offsets[t];
            let steps = self.at(t);
            let mut m = f64::NEG_INFINITY;
            for (lw, step) in lw.iter_mut().zip(steps) {
                *lw += ratio[step.key as usize];
                if *lw > m {
                    m = *lw;
                }
            }
            // e^{m_{t−1} − m_t}: carries a relative weight from one step's scale to the next.
            let carry = if m == f64::NEG_INFINITY {
                0.0
            } else {
                (scale[t] - m).exp()
            };
            scale.push(m);
            let row = &mut cells[t * runs..(t + 1) * runs];
            // Episodes of one length share τ, and the longest come first.
            let mut i = 0;
            while i < steps.len() {
                let len = self.episodes[i].len;
                let end = self.episodes[i..steps.len()]
                    .iter()
                    .position(|e| e.len != len)
                    .map_or(steps.len(), |n| i + n);
                let tau = len - t;
                let at = control.and_then(|c| c.values.slice(tau).map(|v| (c, v)));
                for i in i..end {
                    let step = &steps[i];
                    let mut reward = 0.0;
                    while next_reward == first + i {
                        reward += rewards.next().map_or(0.0, |r| r.1);
                        next_reward = rewards.peek().map_or(usize::MAX, |r| r.0 as usize);
                    }
                    let w = before[i];
                    let after = w * linear[step.key as usize] * carry;
                    let cell = &mut row[self.episodes[i].run];
                    if w > 0.0 || reward != 0.0 {
                        let (mut v, mut q) = (0.0, 0.0);
                        if let Some(c) = control {
                            let key = step.key as usize;
                            if t == 0 {
                                // The target starts in its own initial state whatever the
                                // behaviour's first state became (a removed initial state has
                                // no counterpart).
                                let initial = Some(c.plan.initial());
                                let plan = StepPlan::new(target, c, step, initial, true);
                                (v, q) = plan.values(c, step, tau, after > 0.0);
                            } else {
                                if fast[key].len == UNKNOWN {
                                    let j = target.state_of(step.state).map(usize::from);
                                    let plan = StepPlan::new(target, c, step, j, step.entering);
                                    fast[key] = plan.rows(c, step).unwrap_or(Rows {
                                        len: SLOW,
                                        ..Rows::UNKNOWN
                                    });
                                    plans[key] = Some(plan);
                                }
                                let f = &fast[key];
                                (v, q) = match (&at, &plans[key]) {
                                    (Some((c, at)), _) if f.len != SLOW => {
                                        f.values(c, at, step, after > 0.0)
                                    }
                                    (_, Some(plan)) => plan.values(c, step, tau, after > 0.0),
                                    _ => (0.0, 0.0),
                                };
                            }
                        }
                        cell.a += w * (reward + v);
                        cell.p += w * reward;
                        cell.b += after * q;
                    }
                    cell.s += after;
                    before[i] = after;
                }
                i = end;
            }
        }
        let exp_scale = scale
            .iter()
            .map(|&m| if m > f64::NEG_INFINITY { m.exp() } else { 0.0 })
            .collect();
        DecisionSums {
            runs: self.runs,
            horizon,
            scale,
            exp_scale,
            cells,
            episodes,
        }
    }
}

/// How the steps of one key read the model's values under the target: the key fixes the
/// behaviour state, whether the step enters it, the exact observation (where not entering) and
/// the action, so the target state, the logged action's destination and the action
/// distribution are the same at each of its steps.
#[derive(Clone, Copy, Debug)]
struct StepPlan {
    /// The target state (`None`: the behaviour state has none, and no control variate).
    state: Option<usize>,
    /// Read V from the state values (entering, or no class lumps observations); else V is
    /// the mean of Q over `moves` at the exact observation.
    direct: bool,
    entering: bool,
    /// The slot of the logged action's destination (`None`: the target cannot take it).
    logged: Option<usize>,
    /// (probability, slot) of each action the target takes at the exact observation.
    moves: [(f64, usize); MOVES],
    len: usize,
}

const MOVES: usize = MAX_TRANSITIONS + 1;

/// A [`StepPlan`] with the model's rows (context 0; the row of context k is that plus k), where
/// every one is kept, per floor class: a key that does not enter knows its class, one that
/// enters (whose steps stay) has a row per class. Small, so that the plans of all keys stay in
/// cache.
#[derive(Clone, Copy, Debug)]
struct Rows {
    /// Moves (0: read V at `x` + k); [`UNKNOWN`] before the key's plan is worked out, [`SLOW`]
    /// where it has no rows.
    len: u32,
    /// Per floor class, x of context 0 (read directly).
    x: [u32; CLASSES],
    /// Per floor class, the logged action's destination ([`NONE`]: the target cannot take it).
    logged: [u32; CLASSES],
    rows: [u32; MOVES],
    p: [f64; MOVES],
}

/// Floor classes of the model ([`super::model::Resolution::observations`]).
const CLASSES: usize = 3;
const UNKNOWN: u32 = u32::MAX;
const SLOW: u32 = u32::MAX - 1;
const NONE: u32 = u32::MAX;

impl Rows {
    const UNKNOWN: Rows = Rows {
        len: UNKNOWN,
        x: [0; CLASSES],
        logged: [NONE; CLASSES],
        rows: [0; MOVES],
        p: [0.0; MOVES],
    };

    /// [`StepPlan::values`] from the values of the step's τ.
    #[inline]
    fn values(
        &self,
        c: &ControlVariates<'_>,
        at: &ValuesAt<'_>,
        step: &DecisionStep,
        weighted: bool,
    ) -> (f64, f64) {
        let k = c.plan.context(step.age, step.memory);
        let o = c.model.resolution.index(step.observation);
        let v = if self.len == 0 {
            at.value(self.x[o] as usize + k)
        } else {
            let n = self.len as usize;
            self.p[..n]
                .iter()
                .zip(&self.rows[..n])
                .map(|(&p, &b)| p * at.action(b as usize + k))
                .sum()
        };
        let q = if weighted && self.logged[o] != NONE {
            at.action(self.logged[o] as usize + k)
        } else {
            0.0
        };
        (v * c.scale, q * c.scale)
    }
}

impl StepPlan {
    fn new(
        target: &Target,
        c: &ControlVariates<'_>,
        step: &DecisionStep,
        state: Option<usize>,
        entering: bool,
    ) -> StepPlan {
        let mut plan = StepPlan {
            state,
            direct: entering || !c.model.resolution.lumps(step.observation),
            entering,
            logged: None,
            moves: [(0.0, 0); MOVES],
            len: 0,
        };
        let Some(j) = state else {
            return plan;
        };
        let machine = c.machine;
        plan.logged = destination(target, machine, step, j).map(slot);
        if !plan.direct {
            let d = TransitionDistribution::of_state(&machine.states()[j], step.observation, false);
            plan.moves[0] = (d.stay, 0);
            plan.len = 1;
            for (t, &p) in machine.states()[j].transitions.iter().zip(d.takes()) {
                if p > 0.0 {
                    plan.moves[plan.len] = (p, slot((t.destination as usize, true)));
                    plan.len += 1;
                }
            }
        }
        plan
    }

    /// The plan's Q rows, where the key does not enter its state and every row it reads was
    /// kept.
    fn rows(&self, c: &ControlVariates<'_>, step: &DecisionStep) -> Option<Rows> {
        let j = self.state?;
        if c.values.is_empty_table() || c.model.resolution.observations() != CLASSES {
            return None;
        }
        let mut rows = Rows {
            len: self.len as u32,
            ..Rows::UNKNOWN
        };
        // An entering key's steps may be on any floor class; the others', on the key's own.
        let classes = if self.entering {
            0..CLASSES
        } else {
            let o = c.model.resolution.index(step.observation);
            o..o + 1
        };
        for o in classes {
            let block = |slot: usize| c.values.action_block(j, o, slot).map(|b| b as u32);
            rows.x[o] = c.plan.index(j, self.entering, o, 0) as u32;
            if let Some(s) = self.logged {
                rows.logged[o] = block(s)?;
            }
            for (i, &(p, s)) in self.moves[..self.len].iter().enumerate() {
                rows.rows[i] = block(s)?;
                rows.p[i] = p;
            }
        }
        Some(rows)
    }

    /// V^τ(x_t) and Q^τ(x_t, a_t) at `step` with `tau` steps to go, in reward units (Q = 0
    /// where the target has no weight left after the step).
    #[inline]
    fn values(
        &self,
        c: &ControlVariates<'_>,
        step: &DecisionStep,
        tau: usize,
        weighted: bool,
    ) -> (f64, f64) {
        let Some(j) = self.state else {
            return (0.0, 0.0);
        };
        let k = c.plan.context(step.age, step.memory);
        let o = c.model.resolution.index(step.observation);
        let x = (j, o, k);
        let q_of = |slot: usize| {
            if tau < 2 {
                return 0.0;
            }
            c.values.action(tau, x, slot).unwrap_or_else(|| {
                let to = if slot == 0 {
                    (j, false)
                } else {
                    (slot - 1, true)
                };
                c.model.action_value(c.plan, c.values, tau, x, to)
            })
        };
        let v = if self.direct {
            c.values.at(tau).get(c.plan.index(j, self.entering, o, k))
        } else {
            self.moves[..self.len]
                .iter()
                .map(|&(p, s)| p * q_of(s))
                .sum()
        };
        let q = match self.logged {
            Some(s) if weighted => q_of(s),
            _ => 0.0,
        };
        (v * c.scale, q * c.scale)
    }
}

/// Where the target goes on the logged action of `step` in target state `j` (`None`: it
/// cannot take it).
fn destination(
    target: &Target,
    machine: &Machine,
    step: &DecisionStep,
    j: usize,
) -> Option<(usize, bool)> {
    let action = if step.action == 0 {
        Action::Stay
    } else {
        Action::Take(step.action - 1)
    };
    match target.action_of(step.state, action)? {
        Action::Stay => Some((j, false)),
        Action::Take(k) => machine.states()[j]
            .transitions
            .get(k as usize)
            .map(|t| (t.destination as usize, true)),
    }
}

impl DecisionSums {
    /// The four estimates, per robot, on the runs `runs` (with repetition).
    pub fn estimates(&self, runs: &[usize]) -> DecisionEstimates {
        let h = self.horizon;
        let n: f64 = runs.iter().map(|&r| self.episodes[r]).sum();
        if n == 0.0 {
            return DecisionEstimates {
                pdis: None,
                cwpdis: None,
                dr: None,
                wdr: None,
            };
        }
        let (mut pdis, mut cwpdis, mut dr, mut wdr) = (0.0, 0.0, 0.0, 0.0);
        // Σ_i w_{t−1} at t = 0 is n, at scale m_{−1} = 0.
        let mut s_before = n;
        for t in 0..h {
            let (mut a, mut b, mut s, mut p) = (0.0, 0.0, 0.0, 0.0);
            let row = &self.cells[t * self.runs..(t + 1) * self.runs];
            for &r in runs {
                let c = &row[r];
                a += c.a;
                b += c.b;
                s += c.s;
                p += c.p;
            }
            if self.scale[t] > f64::NEG_INFINITY {
                let e = self.exp_scale[t];
                pdis += e * p;
                dr += e * a;
            }
            if self.scale[t + 1] > f64::NEG_INFINITY {
                dr -= self.exp_scale[t + 1] * b;
            }
            if s_before > 0.0 {
                cwpdis += p / s_before;
                wdr += a / s_before;
            }
            if s > 0.0 {
                wdr -= b / s;
            }
            s_before = s;
        }
        let finite = |v: f64| v.is_finite().then_some(v);
        DecisionEstimates {
            pdis: finite(pdis / n),
            cwpdis: finite(cwpdis),
            dr: finite(dr / n),
            wdr: finite(wdr),
        }
    }

    pub fn runs(&self) -> usize {
        self.runs
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pfsm_shared::Ground;

    fn step(key: u32) -> DecisionStep {
        DecisionStep {
            key,
            state: 0,
            entering: false,
            memory: 0,
            age: 0,
            observation: Observation {
                ground: Ground::White,
                neighbours: 0,
            },
            action: 0,
        }
    }

    /// An episode: its run, its steps, its rewards (step, amount).
    type Episode = (usize, Vec<DecisionStep>, Vec<(u32, f64)>);

    /// Episodes of different lengths over three runs, each step with its own key, and rewards.
    fn episodes() -> Vec<Episode> {
        let mut next = 0;
        let mut keys = |n: usize| -> Vec<DecisionStep> {
            (0..n)
                .map(|_| {
                    next += 1;
                    step(next - 1)
                })
                .collect()
        };
        vec![
            (0, keys(3), vec![(0, 1.0), (2, 2.0)]),
            (1, keys(5), vec![(4, 0.5)]),
            (0, keys(1), vec![(0, 3.0)]),
            (2, keys(5), vec![(1, 1.5), (3, 1.0)]),
            (1, keys(4), vec![]),
        ]
    }

    /// The decision data of `episodes`, over three runs.
    fn data(episodes: &[Episode]) -> DecisionData {
        DecisionData::new(
            3,
            episodes
                .iter()
                .map(|(run, steps, rewards)| EpisodeSteps {
                    run: *run,
                    steps,
                    rewards,
                })
                .collect(),
        )
    }

    #[test]
    fn steps_are_kept_in_step_order_longest_episode_first() {
        let episodes = episodes();
        let data = data(&episodes);
        assert_eq!(data.horizon, 5);
        let lengths: Vec<usize> = data.episodes.iter().map(|e| e.len).collect();
        assert_eq!(lengths, [5, 5, 4, 3, 1]);
        let runs: Vec<usize> = data.episodes.iter().map(|e| e.run).collect();
        assert_eq!(runs, [1, 2, 1, 0, 0]);
        // At t = 3 the three longest episodes run: their fourth steps.
        let keys: Vec<u32> = data.at(3).iter().map(|s| s.key).collect();
        assert_eq!(keys, [3 + 3, 9 + 3, 14 + 3]);
        assert_eq!(data.at(4).len(), 2);
        assert_eq!(data.first_step(4).map(|s| s.key), Some(8));
        // Each reward sits at its own step: (episode order, t) → index.
        let total: f64 = data.rewards.iter().map(|r| r.1).sum();
        assert_eq!(total, 9.0);
        let at = |i: usize, t: usize| (data.offsets[t] + i) as u32;
        assert!(data.rewards.contains(&(at(0, 4), 0.5)));
        assert!(data.rewards.contains(&(at(4, 0), 3.0)));
        assert!(data.rewards.contains(&(at(3, 2), 2.0)));
    }

    #[test]
    fn per_decision_sums_match_the_definitions_on_uneven_episodes() {
        let episodes = episodes();
        let data = data(&episodes);
        let keys: usize = episodes.iter().map(|e| e.1.len()).sum();
        // Log ratios spread over a few orders of magnitude, one of them forbidding its action.
        let ratio: Vec<f64> = (0..keys)
            .map(|k| {
                if k == 6 {
                    f64::NEG_INFINITY
                } else {
                    ((k * 7 % 5) as f64 - 2.0) * 0.9
                }
            })
            .collect();
        let machine: Machine = "--nstates 1 --s0 0 --rwm0 5".parse().unwrap();
        let target = Target::identity(&machine);
        let sums = data.sums(&target, &ratio, None);
        let all = [0, 1, 2];
        let got = sums.estimates(&all);

        // PDIS = (1/n) Σ_i Σ_t w_{t−1} e_t; CWPDIS = Σ_t Σ_i w_{t−1} e_t / Σ_i w_{t−1}.
        let n = episodes.len() as f64;
        let weights: Vec<Vec<f64>> = episodes
            .iter()
            .map(|(_, steps, _)| {
                let mut w = 1.0;
                std::iter::once(1.0)
                    .chain(steps.iter().map(|s| {
                        w *= ratio[s.key as usize].exp();
                        w
                    }))
                    .collect()
            })
            .collect();
        let reward = |e: usize, t: usize| -> f64 {
            episodes[e]
                .2
                .iter()
                .filter(|r| r.0 as usize == t)
                .map(|r| r.1)
                .sum()
        };
        // weights[e][t] = w_{t−1} for t = 0..=len: an episode that has ended keeps its last
        // weight in the normaliser (it earns nothing more, as if absorbed).
        let h = data.horizon;
        let (mut num, mut den) = (vec![0.0; h], vec![0.0; h]);
        for (e, w) in weights.iter().enumerate() {
            for (t, &w) in w.iter().enumerate().take(h) {
                num[t] += w * reward(e, t);
                den[t] += w;
            }
        }
        let mut pdis: f64 = num.iter().sum();
        let cwpdis: f64 = num.iter().zip(&den).map(|(n, d)| n / d).sum();
        pdis /= n;
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
        assert!(close(got.pdis.unwrap(), pdis), "{got:?} vs {pdis}");
        assert!(close(got.cwpdis.unwrap(), cwpdis), "{got:?} vs {cwpdis}");
        // Without a model, DR is PDIS.
        assert!(close(got.dr.unwrap(), pdis));
    }
}
