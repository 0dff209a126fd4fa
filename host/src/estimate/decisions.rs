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
//! Weights are products over 1,200 steps: they are kept relative to the largest weight at each
//! step, e^(ln w_t − m_t), so nothing under- or overflows; the per-step scales e^{m_t} come back
//! only where an estimate is not normalised (PDIS, DR), and an overflow there makes the
//! estimate undefined rather than infinite.

use pfsm_shared::{Action, Machine, Observation, TransitionDistribution};

use super::model::{Distributions, ObservationModel, Plan, Values};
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

/// The steps of every episode, with their rewards.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DecisionData {
    pub steps: Vec<DecisionStep>,
    /// Per episode: range into `steps`, its run's index, its rewards (step, amount).
    pub episodes: Vec<DecisionEpisode>,
    /// Number of runs (episodes refer to them by index).
    pub runs: usize,
    /// The longest episode.
    pub horizon: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub struct DecisionEpisode {
    pub start: usize,
    pub len: usize,
    pub run: usize,
    pub rewards: Vec<(u32, f64)>,
}

/// Per run and step, the sums the estimators are made of (relative to the step's scale).
#[derive(Clone, Debug, PartialEq)]
pub struct DecisionSums {
    runs: usize,
    horizon: usize,
    /// m_{t−1} for t = 0..=horizon (m_{−1} = 0); −∞ where no episode has weight.
    scale: Vec<f64>,
    /// [run][t]: Σ w_{t−1}(e_t + V(x_t)), Σ w_t Q(x_t, a_t), Σ w_t, Σ w_{t−1} e_t.
    a: Vec<f64>,
    b: Vec<f64>,
    s: Vec<f64>,
    p: Vec<f64>,
    /// Episodes per run.
    episodes: Vec<f64>,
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
        // First pass: the largest log weight at every step.
        let mut max = vec![f64::NEG_INFINITY; horizon];
        for e in &self.episodes {
            let mut lw = 0.0;
            for (t, step) in self.steps[e.start..e.start + e.len].iter().enumerate() {
                lw += ratio[step.key as usize];
                if lw > max[t] {
                    max[t] = lw;
                }
            }
        }
        let mut scale = Vec::with_capacity(horizon + 1);
        scale.push(0.0);
        scale.extend_from_slice(&max);
        // e^{m_{t−1} − m_t}: carries a relative weight from one step's scale to the next.
        let carry: Vec<f64> = (0..horizon)
            .map(|t| {
                if scale[t + 1] == f64::NEG_INFINITY {
                    0.0
                } else {
                    (scale[t] - scale[t + 1]).exp()
                }
            })
            .collect();
        let linear: Vec<f64> = ratio.iter().map(|r| r.exp()).collect();

        let size = self.runs * horizon;
        let (mut a, mut b, mut s, mut p) = (
            vec![0.0; size],
            vec![0.0; size],
            vec![0.0; size],
            vec![0.0; size],
        );
        let mut episodes = vec![0.0; self.runs];
        // Target state and the destination of each logged action, per behaviour state.
        let machine = &target.machine;
        let target_state: Vec<Option<usize>> = (0..8u8)
            .map(|st| target.state_of(st).map(usize::from))
            .collect();
        let mut distributions = control.map(|_| Distributions::new(machine));
        // Only where a step needs one Q (no condition reads the neighbour count): with the
        // neighbour count lumped, each step asks for every action's Q and the table is larger
        // than the steps it would save (measured: 14 → 16.5 ms on the bench's 4-state data).
        let mut memo = control
            .filter(|c| !c.model.resolution.reads_neighbours)
            .map(|c| ActionValues::new(horizon, c.plan.len(), machine.len()));
        // Beyond where the induction settled, Q is affine in τ: one (A, B) per (x, destination).
        let mut settled = control
            .filter(|c| c.values.settled_after() + 1 < horizon)
            .map(|c| SettledValues::new(c.values.settled_after(), c.plan.len(), machine.len()));
        for e in &self.episodes {
            episodes[e.run] += 1.0;
            let row = e.run * horizon;
            let steps = &self.steps[e.start..e.start + e.len];
            let mut rewards = e.rewards.iter().peekable();
            // w_{t−1} relative to m_{t−1}; w_{−1} = 1 = e^{m_{−1}}.
            let mut before = 1.0;
            for (t, step) in steps.iter().enumerate() {
                let reward = match rewards.peek() {
                    Some(&&(at, r)) if at as usize == t => {
                        rewards.next();
                        r
                    }
                    _ => 0.0,
                };
                let after = before * linear[step.key as usize] * carry[t];
                if before > 0.0 || reward != 0.0 {
                    let mut v = 0.0;
                    let mut q = 0.0;
                    if let Some(c) = control {
                        let tau = e.len - t;
                        // The target starts in its own initial state whatever the behaviour's
                        // first state became (a removed initial state has no counterpart).
                        let j = if t == 0 {
                            Some(c.plan.initial())
                        } else {
                            target_state[step.state as usize]
                        };
                        if let Some(j) = j {
                            let o = c.model.resolution.index(step.observation);
                            let k = c.plan.context(step.age, step.memory);
                            let logged = if after > 0.0 {
                                destination(target, machine, step, j)
                            } else {
                                None
                            };
                            let x = (j, o, k);
                            let xi = c.plan.index(j, false, o, k);
                            let mut q_of = |to: (usize, bool)| {
                                if let Some(s) = settled.as_mut().filter(|s| tau > s.after + 1) {
                                    let (a, b) = s.get(xi, to, || {
                                        c.model.settled_action_value(c.plan, c.values, x, to)
                                    });
                                    return a + (tau - 1 - s.after) as f64 * b;
                                }
                                match memo.as_mut() {
                                    Some(m) => m.get(tau, xi, to, || {
                                        c.model.action_value(c.plan, c.values, tau, x, to)
                                    }),
                                    None => c.model.action_value(c.plan, c.values, tau, x, to),
                                }
                            };
                            if step.entering
                                || t == 0
                                || !c.model.resolution.lumps(step.observation)
                            {
                                v = c.values.at(tau).get(c.plan.index(
                                    j,
                                    step.entering || t == 0,
                                    o,
                                    k,
                                ));
                                q = logged.map_or(0.0, &mut q_of);
                            } else {
                                let d = distributions
                                    .as_mut()
                                    .map(|d| *d.get(j, step.observation))
                                    .unwrap_or(TransitionDistribution::STAY);
                                (v, q) = ObservationModel::values_at(machine, &d, j, logged, q_of);
                            }
                            v *= c.scale;
                            q *= c.scale;
                        }
                    }
                    a[row + t] += before * (reward + v);
                    p[row + t] += before * reward;
                    b[row + t] += after * q;
                }
                s[row + t] += after;
                before = after;
            }
        }
        DecisionSums {
            runs: self.runs,
            horizon,
            scale,
            a,
            b,
            s,
            p,
            episodes,
        }
    }
}

/// Q^τ(x, a) computed once per (τ, x, destination): with every episode as long as the run, the
/// robots of all runs meet the same few (τ, x) at each step.
struct ActionValues {
    /// Destination slots: stay, then enter each target state.
    slots: usize,
    len: usize,
    /// NaN where not computed yet.
    values: Vec<f64>,
}

impl ActionValues {
    fn new(horizon: usize, len: usize, states: usize) -> Self {
        let slots = states + 1;
        ActionValues {
            slots,
            len,
            values: vec![f64::NAN; (horizon + 1) * len * slots],
        }
    }

    /// Q for destination `to` at (τ, x), computed by `f` the first time.
    #[inline]
    fn get(&mut self, tau: usize, x: usize, to: (usize, bool), f: impl FnOnce() -> f64) -> f64 {
        let i = (tau * self.len + x) * self.slots + slot(to);
        match self.values.get(i) {
            Some(v) if !v.is_nan() => *v,
            Some(_) => {
                let v = f();
                self.values[i] = v;
                v
            }
            None => f(),
        }
    }
}

/// A destination's slot in the Q tables: stay, then enter each target state.
#[inline]
fn slot(to: (usize, bool)) -> usize {
    if to.1 {
        1 + to.0
    } else {
        0
    }
}

/// Q^τ(x, a) = A + (τ − 1 − after)·B beyond the step `after` where the backward induction
/// settled: (A, B) computed once per (x, destination).
struct SettledValues {
    after: usize,
    slots: usize,
    /// NaN where not computed yet.
    values: Vec<(f64, f64)>,
}

impl SettledValues {
    fn new(after: usize, len: usize, states: usize) -> Self {
        let slots = states + 1;
        SettledValues {
            after,
            slots,
            values: vec![(f64::NAN, f64::NAN); len * slots],
        }
    }

    #[inline]
    fn get(&mut self, x: usize, to: (usize, bool), f: impl FnOnce() -> (f64, f64)) -> (f64, f64) {
        let i = x * self.slots + slot(to);
        match self.values.get(i) {
            Some(v) if !v.0.is_nan() => *v,
            Some(_) => {
                let v = f();
                self.values[i] = v;
                v
            }
            None => f(),
        }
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
            for &r in runs {
                let i = r * h + t;
                a += self.a[i];
                b += self.b[i];
                s += self.s[i];
                p += self.p[i];
            }
            let before = self.scale[t];
            let after = self.scale[t + 1];
            if before > f64::NEG_INFINITY {
                let e = before.exp();
                pdis += e * p;
                dr += e * a;
            }
            if after > f64::NEG_INFINITY {
                dr -= after.exp() * b;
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
