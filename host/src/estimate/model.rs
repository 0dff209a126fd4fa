//! A model of what a robot observes while it executes each behaviour, fitted from the behaviour
//! traces, and the target machine's expected reward under it, computed exactly.
//!
//! Per behaviour state s, the floor class and neighbour count a robot sees next step depend on
//! what it sees now and on the mission's reward memory (foraging: whether it carries an object,
//! which says where it has been): a Markov chain P_s(o' | o, k), fitted as transition frequencies.
//! Cells seen rarely are shrunk towards coarser fits (α pseudo-counts each):
//! P_s(o'|o,k) ← P_s(o'|o) ← P_b(o'|o) (pooled over the states running the same behaviour
//! module b as s) ← P_*(o'|o) (pooled over states) ← "stay at o".
//! The memory and the rewards follow the mission's [`RewardDetector`], not the fit.
//!
//! The target's own transition probabilities drive the machine state, so the distribution over
//! (machine state, entering, observation, memory) can be followed for any target: removals,
//! parameter changes, states that become absorbing. Backward induction over the steps to go
//! gives V^τ(x), the expected reward of the remaining τ steps from x, and Q^τ(x, a): the
//! model estimate is the mean V^L(x₀) over the episodes' first steps, and the doubly robust
//! estimators use V and Q as their control variates.
//!
//! What it cannot know: the world a behaviour meets depends on what the robot did before
//! (where an earlier behaviour left it) and on what the other robots do, which the target changes
//! too. The doubly robust estimators correct that bias with importance weights where the data
//! support them.

use std::fmt;

use pfsm_shared::trace::Step;
use pfsm_shared::{Behaviour, Condition, Ground, Machine, Observation, TransitionDistribution};
use sim_hal::RewardDetector;

use super::target::Target;

/// Pseudo-counts of each shrinkage level.
pub const SHRINKAGE: f64 = 2.0;

/// How observations enter the model.
///
/// The chain follows the floor class only. The neighbour count enters through the conditions
/// that read it: at each floor class, a state's action distribution is averaged over the
/// neighbour counts its behaviour state saw there. With 85% of the range-and-bearing packets
/// lost the count a robot perceives is mostly noise from one step to the next, and following
/// it as a chain dimension multiplied the model's size (and the bootstrap's cost) by the
/// number of count classes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Resolution {
    /// Whether a condition of either machine reads the neighbour count.
    pub reads_neighbours: bool,
}

impl Resolution {
    /// The resolution needed for the conditions of both machines.
    pub fn for_machines(a: &Machine, b: &Machine) -> Resolution {
        let reads = |m: &Machine| {
            m.states().iter().any(|s| {
                s.transitions.iter().any(|t| {
                    matches!(
                        t.condition,
                        Condition::NeighborsCount { .. } | Condition::InvertedNeighborsCount { .. }
                    )
                })
            })
        };
        Resolution {
            reads_neighbours: reads(a) || reads(b),
        }
    }

    /// Number of observation classes.
    pub fn observations(self) -> usize {
        3
    }

    /// The class of an observation.
    #[inline]
    pub fn index(self, o: Observation) -> usize {
        o.ground as usize
    }

    fn ground(self, index: usize) -> Ground {
        match index {
            0 => Ground::Black,
            1 => Ground::Gray,
            _ => Ground::White,
        }
    }

    /// Whether the class of `o` stands for several observations the conditions tell apart.
    #[inline]
    pub fn lumps(self, _o: Observation) -> bool {
        self.reads_neighbours
    }
}

const FINE: Resolution = Resolution {
    reads_neighbours: false,
};

/// Age classes of the current floor class: steps since it began, in [0, 4), [4, 16), [16, 64)
/// and 64 or more. How long a robot has been on grey says how far it may be from the patch it
/// left, which a first-order chain forgets: a carrying robot just off a source goes back to it
/// far more often than one that has wandered for a minute.
pub const AGE_BOUNDS: [u32; 3] = [4, 16, 64];
/// Number of age classes.
pub const AGES: usize = AGE_BOUNDS.len() + 1;
/// The memory conditions the chain only in the first age classes (under 16 steps on the floor
/// class): it says where a robot comes from while it is still near that patch. Later it says
/// more about which robots the behaviour data happen to hold there than about the world — in
/// foraging, the few explorers still carrying far from a source are the ones that grazed it —
/// so the chain pools both memories. Measured on two removals (exploration left alone), the
/// model was 47% and 34% low conditioning on the memory at every age, 22% and 34% low never
/// conditioning on it, and +8% and −9% with this choice.
pub const MEMORY_AGES: usize = 2;

/// The age class of `age` steps on the current floor class.
#[inline]
pub fn age_class(age: u32) -> u8 {
    AGE_BOUNDS.iter().filter(|&&b| age >= b).count() as u8
}

/// The age class of every step of `steps`, into `out`.
pub fn age_classes(steps: &[Step], out: &mut Vec<u8>) {
    out.clear();
    let mut age = 0u32;
    for (t, step) in steps.iter().enumerate() {
        if t > 0 && step.observation.ground == steps[t - 1].observation.ground {
            age = age.saturating_add(1);
        } else {
            age = 0;
        }
        out.push(age_class(age));
    }
}

/// Observation transition counts per run, at the finest resolution.
///
/// A step's context c = (age class, detector memory) is what the next observation is
/// conditioned on besides the observation itself.
#[derive(Clone, Debug, PartialEq)]
pub struct ObservationCounts {
    pub detector: RewardDetector,
    states: usize,
    /// The behaviour module of each state (AutoMoDe's module id, [`Behaviour::id`]).
    kinds: Vec<u8>,
    memories: usize,
    runs: usize,
    /// [run][s][o][c][o'], o at [`FINE`] resolution.
    transitions: Vec<f64>,
    /// Per floor class and age class, steps that stayed on the floor class and those of them
    /// that moved on to the next age class.
    ageing: [[(f64, f64); AGES]; 3],
    /// Steps executed in each behaviour state, over all runs.
    pub executed: Vec<u64>,
    /// How often each neighbour count was seen, per behaviour state and floor class.
    neighbours: Vec<[[f64; 256]; 3]>,
}

impl ObservationCounts {
    /// Counts for a machine whose states run the behaviour modules `kinds` (one
    /// [`Behaviour::id`] per state).
    pub fn new(detector: RewardDetector, kinds: Vec<u8>, runs: usize) -> Self {
        let memories = detector.memories();
        let o = FINE.observations();
        let states = kinds.len();
        ObservationCounts {
            detector,
            states,
            kinds,
            memories,
            runs,
            transitions: vec![0.0; runs * states * o * AGES * memories * o],
            ageing: [[(0.0, 0.0); AGES]; 3],
            executed: vec![0; states],
            neighbours: vec![[[0.0; 256]; 3]; states],
        }
    }

    fn contexts(&self) -> usize {
        AGES * self.memories
    }

    fn cell(&self, run: usize, s: usize, o: usize, c: usize) -> usize {
        let n = FINE.observations();
        (((run * self.states + s) * n + o) * self.contexts() + c) * n
    }

    /// Adds the steps of one episode of run `run` (`memory[t]`, `age[t]`: the detector's
    /// memory and the age class at t).
    pub fn add(&mut self, run: usize, steps: &[Step], memory: &[u8], age: &[u8]) {
        for (t, step) in steps.iter().enumerate() {
            let s = step.state as usize;
            self.executed[s] += 1;
            let o = step.observation;
            self.neighbours[s][o.ground as usize][o.neighbours as usize] += 1.0;
            if let Some(next) = steps.get(t + 1) {
                let c = age[t] as usize * self.memories + memory[t] as usize;
                let cell = self.cell(run, s, FINE.index(o), c);
                self.transitions[cell + FINE.index(next.observation)] += 1.0;
                if next.observation.ground == o.ground {
                    let entry = &mut self.ageing[o.ground as usize][age[t] as usize];
                    entry.0 += 1.0;
                    if age[t + 1] != age[t] {
                        entry.1 += 1.0;
                    }
                }
            }
        }
    }

    /// These counts with state s's joined, for each `(s, other, share)`, by the counts of
    /// `other`'s state 0, scaled so that they make `share` of s's total. They are spread over the
    /// runs in proportion to each run's own steps in s (evenly where s has none), so that a
    /// resample of the runs keeps them in proportion.
    pub fn joined(&self, joins: &[(usize, &ObservationCounts, f64)]) -> ObservationCounts {
        let mut out = self.clone();
        let n = FINE.observations();
        let c_count = self.contexts();
        for &(s, other, share) in joins {
            if other.states != 1 || other.memories != self.memories || share <= 0.0 {
                continue;
            }
            let block = n * c_count * n;
            let run_total = |r: usize| -> f64 {
                self.transitions[self.cell(r, s, 0, 0)..][..block]
                    .iter()
                    .sum()
            };
            let totals: Vec<f64> = (0..self.runs).map(run_total).collect();
            let data_total: f64 = totals.iter().sum();
            let mut alone = vec![0.0; block];
            for r in 0..other.runs {
                let from = other.cell(r, 0, 0, 0);
                for (a, &v) in alone.iter_mut().zip(&other.transitions[from..from + block]) {
                    *a += v;
                }
            }
            let alone_total: f64 = alone.iter().sum();
            if alone_total == 0.0 {
                continue;
            }
            // A state the data never ran is the alone runs' entirely.
            if out.executed[s] == 0 {
                out.executed[s] = other.executed[0];
            }
            // share = J / (data + J): the joined mass J.
            let joined = if data_total > 0.0 {
                data_total * share / (1.0 - share)
            } else {
                alone_total
            };
            for (r, &t) in totals.iter().enumerate() {
                let part = if data_total > 0.0 {
                    t / data_total
                } else {
                    1.0 / self.runs as f64
                };
                let scale = joined * part / alone_total;
                let to = self.cell(r, s, 0, 0);
                for (d, &a) in out.transitions[to..to + block].iter_mut().zip(&alone) {
                    *d += scale * a;
                }
            }
        }
        out
    }

    /// Fits the model at `resolution` from the runs `runs` (with repetition, as a bootstrap
    /// resample lists them).
    pub fn fit(&self, runs: &[usize], resolution: Resolution) -> ObservationModel {
        self.fit_weighted(runs.iter().map(|&r| (r, 1.0)), resolution)
    }

    /// Fits the model with run `r`'s counts weighted by `w` for each `(r, w)` (a run listed
    /// twice counts twice): the linearised bootstrap differentiates the estimate in the runs'
    /// weights.
    pub fn fit_weighted(
        &self,
        runs: impl Iterator<Item = (usize, f64)>,
        resolution: Resolution,
    ) -> ObservationModel {
        let n = resolution.observations();
        let fine = FINE.observations();
        let k_count = self.memories;
        let c_count = self.contexts();
        let coarse = |o: usize| o;
        // counts[s][o][c][o'] at the requested resolution.
        let mut counts = vec![0.0; self.states * n * c_count * n];
        for (run, weight) in runs {
            for s in 0..self.states {
                for o in 0..fine {
                    for c in 0..c_count {
                        let cell = self.cell(run, s, o, c);
                        let row = &self.transitions[cell..cell + fine];
                        if row.iter().all(|&v| v == 0.0) {
                            continue;
                        }
                        let to = ((s * n + coarse(o)) * c_count + c) * n;
                        for (o2, &v) in row.iter().enumerate() {
                            counts[to + coarse(o2)] += weight * v;
                        }
                    }
                }
            }
        }
        let row_of = |s: usize, o: usize, c: usize| ((s * n + o) * c_count + c) * n;
        // The counts from o of the states `keep` accepts, summed over every context.
        let summed = |o: usize, keep: &dyn Fn(usize) -> bool| -> Vec<f64> {
            let mut row = vec![0.0; n];
            for s in (0..self.states).filter(|&s| keep(s)) {
                for c in 0..c_count {
                    let from = row_of(s, o, c);
                    for (r, &v) in row.iter_mut().zip(&counts[from..from + n]) {
                        *r += v;
                    }
                }
            }
            row
        };
        // Level 0: pooled over states and contexts, shrunk towards staying.
        let mut p_pooled = vec![0.0; n * n];
        for o in 0..n {
            let row = summed(o, &|_| true);
            let total: f64 = row.iter().sum();
            for o2 in 0..n {
                let stay = if o2 == o { SHRINKAGE } else { 0.0 };
                p_pooled[o * n + o2] = (row[o2] + stay) / (total + SHRINKAGE);
            }
        }
        let shrink = |row: &[f64], prior: &[f64]| -> Vec<f64> {
            let total: f64 = row.iter().sum();
            row.iter()
                .zip(prior)
                .map(|(&c, &p)| (c + SHRINKAGE * p) / (total + SHRINKAGE))
                .collect()
        };
        // Level 1: pooled over the states of each behaviour module, shrunk towards level 0: a
        // state the robots rarely ran borrows what the same behaviour did elsewhere in the
        // machine, not what the machine's most frequent behaviour did.
        let kinds = Behaviour::COUNT as usize;
        let mut p_kind = vec![0.0; kinds * n * n];
        // Only the modules some state runs: the others' rows are never read.
        for kind in (0..kinds).filter(|&k| self.kinds.contains(&(k as u8))) {
            for o in 0..n {
                let row = summed(o, &|s| self.kinds[s] as usize == kind);
                let shrunk = shrink(&row, &p_pooled[o * n..(o + 1) * n]);
                p_kind[(kind * n + o) * n..(kind * n + o + 1) * n].copy_from_slice(&shrunk);
            }
        }
        let ageing: Vec<f64> = self
            .ageing
            .iter()
            .flat_map(|g| {
                g.iter()
                    .map(|&(stay, moved)| if stay > 0.0 { moved / stay } else { 0.0 })
            })
            .collect();
        let mut successors = Vec::with_capacity(self.states * n * c_count);
        for s in 0..self.states {
            let kind = self.kinds[s] as usize;
            for o in 0..n {
                let prior = &p_kind[(kind * n + o) * n..(kind * n + o + 1) * n];
                // Level 2: the state, every context.
                let state_row = summed(o, &|t| t == s);
                let p_state = shrink(&state_row, prior);
                for age in 0..AGES {
                    // Level 3: the state and the age class, every memory.
                    let mut age_row = vec![0.0; n];
                    for k in 0..k_count {
                        let from = row_of(s, o, age * k_count + k);
                        for o2 in 0..n {
                            age_row[o2] += counts[from + o2];
                        }
                    }
                    let p_age = shrink(&age_row, &p_state);
                    for k in 0..k_count {
                        let from = row_of(s, o, age * k_count + k);
                        // Level 4: the state, age class and memory.
                        let p = if age < MEMORY_AGES {
                            shrink(&counts[from..from + n], &p_age)
                        } else {
                            p_age.clone()
                        };
                        let g = resolution.ground(o);
                        let mut list = Vec::new();
                        for (o2, &p) in p.iter().enumerate().filter(|(_, &p)| p > 0.0) {
                            let g2 = resolution.ground(o2);
                            let (memory, reward) = self.detector.advance(k as u8, g2);
                            let context = |a: usize| (a * k_count + memory as usize) as u8;
                            let mut push = |context: u8, probability: f64| {
                                if probability > 0.0 {
                                    list.push(Successor {
                                        observation: o2 as u16,
                                        context,
                                        probability,
                                        reward,
                                    });
                                }
                            };
                            if g2 != g {
                                push(context(0), p);
                            } else if age + 1 < AGES {
                                let moved = ageing[g as usize * AGES + age];
                                push(context(age), p * (1.0 - moved));
                                push(context(age + 1), p * moved);
                            } else {
                                push(context(age), p);
                            }
                        }
                        successors.push(list);
                    }
                }
            }
        }
        ObservationModel {
            resolution,
            states: self.states,
            contexts: c_count,
            memories: k_count,
            successors,
            neighbours: self.neighbours.clone(),
        }
    }
}

/// One possible next observation class.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Successor {
    observation: u16,
    /// Age class and memory after the step.
    context: u8,
    probability: f64,
    reward: f64,
}

/// The fitted chains P_s(o' | o, k).
#[derive(Clone, Debug, PartialEq)]
pub struct ObservationModel {
    pub resolution: Resolution,
    states: usize,
    /// Contexts (age class × memory) and memories.
    contexts: usize,
    memories: usize,
    /// [s][o][c] → successors.
    successors: Vec<Vec<Successor>>,
    /// Neighbour counts seen per behaviour state and floor class.
    neighbours: Vec<[[f64; 256]; 3]>,
}

/// Why the model cannot estimate a target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ModelError {
    /// A target state the target can reach runs a behaviour state the data never executed.
    NeverExecuted { state: u8, behaviour_state: u8 },
    /// The mission's reward is not observable step by step: the model has nothing to predict.
    Unobservable,
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelError::NeverExecuted {
                state,
                behaviour_state,
            } => write!(
                f,
                "target state {state} runs behaviour state {behaviour_state}, which the data never \
                 executed: nothing says what a robot would observe there"
            ),
            ModelError::Unobservable => write!(
                f,
                "the mission's reward shows in no robot's trace: the model has nothing to predict"
            ),
        }
    }
}

/// The target as the model follows it: per target state, its behaviour state and the action
/// distribution at each observation class.
#[derive(Clone, Debug)]
pub struct Plan {
    states: usize,
    observations: usize,
    contexts: usize,
    memories: usize,
    /// Behaviour state of each target state.
    behaviour: Vec<usize>,
    /// [j][o] → (P(stay), [(P(take), destination)]).
    actions: Vec<(f64, Vec<(f64, usize)>)>,
    /// States reachable from the initial one through the machine's transitions.
    reachable: Vec<bool>,
    initial: usize,
}

impl Plan {
    /// The target's plan under `model`; fails when a reachable target state's behaviour was never
    /// executed.
    pub fn new(
        target: &Target,
        model: &ObservationModel,
        executed: &[u64],
    ) -> Result<Plan, ModelError> {
        for j in reachable(&target.machine) {
            let s = target.behaviour_state_of(j as u8).unwrap_or(0);
            if executed.get(s as usize).copied().unwrap_or(0) == 0 {
                return Err(ModelError::NeverExecuted {
                    state: j as u8,
                    behaviour_state: s,
                });
            }
        }
        Ok(Plan::build(target, model))
    }

    /// The behaviour machine's own plan. A state of it that the machine can reach but the robots
    /// never did (a transition too rare to fire in the data) follows the chain pooled over the
    /// executed states of its behaviour module (over all executed states if none ran it), the
    /// fit's prior for a state without data: its share of the expected
    /// reward is that of a state the data say is rarely reached, and refusing the behaviour
    /// would leave every target of these data without a model estimate.
    pub fn for_behaviour(behaviour: &Target, model: &ObservationModel) -> Plan {
        Plan::build(behaviour, model)
    }

    fn build(target: &Target, model: &ObservationModel) -> Plan {
        let machine = &target.machine;
        let res = model.resolution;
        let n = res.observations();
        let behaviour: Vec<usize> = (0..machine.len() as u8)
            .map(|j| target.behaviour_state_of(j).unwrap_or(0) as usize)
            .collect();
        let mut reach = vec![false; machine.len()];
        for j in reachable(machine) {
            reach[j] = true;
        }
        let mut actions = Vec::with_capacity(machine.len() * n);
        for (j, state) in machine.states().iter().enumerate() {
            for o in 0..n {
                let d = model.distribution(state, behaviour[j], o);
                let takes = state
                    .transitions
                    .iter()
                    .zip(d.takes())
                    .filter(|(_, &p)| p > 0.0)
                    .map(|(t, &p)| (p, t.destination as usize))
                    .collect();
                actions.push((d.stay, takes));
            }
        }
        Plan {
            states: machine.len(),
            observations: n,
            contexts: model.contexts,
            memories: model.memories,
            behaviour,
            actions,
            reachable: reach,
            initial: 0,
        }
    }

    /// Number of model states x = (target state, entering, observation class, context).
    pub fn len(&self) -> usize {
        self.states * 2 * self.observations * self.contexts
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Index of x; `context` from [`Plan::context`].
    #[inline]
    pub fn index(&self, state: usize, entering: bool, observation: usize, context: usize) -> usize {
        ((state * 2 + entering as usize) * self.observations + observation) * self.contexts
            + context
    }

    /// The context of a step with age class `age` and detector memory `memory`.
    #[inline]
    pub fn context(&self, age: u8, memory: u8) -> usize {
        age as usize * self.memories + memory as usize
    }

    /// The initial target state.
    pub fn initial(&self) -> usize {
        self.initial
    }

    /// P(stay) and [(P(take), destination)] of target state `j` on observation class `o`.
    pub fn actions(&self, j: usize, o: usize) -> (f64, &[(f64, usize)]) {
        let (stay, takes) = &self.actions[j * self.observations + o];
        (*stay, takes)
    }

    /// The behaviour state whose observations target state `j` follows.
    pub fn behaviour_state(&self, j: usize) -> usize {
        self.behaviour[j]
    }
}

/// States reachable from state 0 through the machine's transitions.
fn reachable(machine: &Machine) -> Vec<usize> {
    let seen = machine.reachable();
    (0..machine.len()).filter(|&s| seen[s]).collect()
}

impl ObservationModel {
    /// The action distribution of `state`, run by behaviour state `s`, on floor class `o`:
    /// averaged over the neighbour counts `s` saw there (over every state's, where `s` was never
    /// on that floor) when a condition reads them.
    fn distribution(
        &self,
        state: &pfsm_shared::State,
        s: usize,
        o: usize,
    ) -> TransitionDistribution {
        let ground = self.resolution.ground(o);
        let exact = |neighbours: u8| {
            TransitionDistribution::of_state(state, Observation { ground, neighbours }, false)
        };
        if !self.resolution.reads_neighbours {
            return exact(0);
        }
        let own = &self.neighbours[s.min(self.neighbours.len() - 1)][ground as usize];
        let pooled: Vec<f64> = (0..256)
            .map(|n| self.neighbours.iter().map(|h| h[ground as usize][n]).sum())
            .collect();
        let seen: &[f64] = if own.iter().any(|&c| c > 0.0) {
            own
        } else {
            &pooled
        };
        let total: f64 = seen.iter().sum();
        if total == 0.0 {
            return exact(0);
        }
        let mut mean = TransitionDistribution::STAY;
        mean.stay = 0.0;
        mean.len = state.transitions.len();
        for (count, &c) in seen.iter().enumerate().filter(|(_, &c)| c > 0.0) {
            let d = exact(count as u8);
            let w = c / total;
            mean.stay += w * d.stay;
            for (m, p) in mean.take.iter_mut().zip(d.take) {
                *m += w * p;
            }
        }
        mean
    }

    /// The chain from (behaviour state s, observation class o, context c): each next
    /// (observation class, context, probability, reward).
    pub fn successors_of(&self, s: usize, o: usize, c: usize) -> Vec<(usize, usize, f64, f64)> {
        self.successors(s, o, c)
            .iter()
            .map(|x| {
                (
                    x.observation as usize,
                    x.context as usize,
                    x.probability,
                    x.reward,
                )
            })
            .collect()
    }

    fn successors(&self, s: usize, o: usize, k: usize) -> &[Successor] {
        &self.successors[(s * self.resolution.observations() + o) * self.contexts + k]
    }

    /// Expected reward of moving on from (behaviour state s, o, k) into target state `to`
    /// (entering or not), with `next` = V^{τ−1}.
    #[inline]
    fn continuation(
        &self,
        plan: &Plan,
        s: usize,
        o: usize,
        k: usize,
        to: (usize, bool),
        next: Row<'_>,
    ) -> f64 {
        let mut sum = 0.0;
        for succ in self.successors(s, o, k) {
            let x = plan.index(to.0, to.1, succ.observation as usize, succ.context as usize);
            sum += succ.probability * (succ.reward + next.get(x));
        }
        sum
    }

    /// V^τ for τ = 0..=horizon (V^0 = V^1 = 0: the last logged step has no next step to earn
    /// in), every τ when `keep_all`, else only V^horizon. With `keep_all` the action values
    /// Q^τ the induction goes through are kept too ([`Values::action`]): the doubly robust
    /// estimators read one or more at every logged step.
    ///
    /// Once V^τ − V^{τ−1} stops changing (to [`SETTLED`]), every further step adds the same
    /// increment: the induction stops there and V^τ for later τ is V^settled plus the increment
    /// times the steps beyond. On the reproduction's machines the chains settle after a few
    /// hundred of the 1,200 steps, which is most of the estimators' cost saved.
    pub fn values(&self, plan: &Plan, horizon: usize, keep_all: bool) -> Values {
        let op = self.operator(plan);
        let len = plan.len();
        let rows = op.rows();
        // V^0 … V^kept and Q^0 … Q^kept(+1), one τ after the other: the estimators read the
        // robots' steps in step order, so each step's values sit together.
        let mut all = Vec::new();
        let mut actions = Vec::new();
        let mut prev = vec![0.0; len];
        let mut cur = vec![0.0; len];
        let mut q = vec![0.0; rows];
        let mut step = vec![0.0; len];
        if keep_all {
            // Room for every τ at once (only what is written is touched): growing the tables
            // copied them.
            all.reserve((horizon + 1) * len);
            actions.reserve((horizon + 2) * rows);
            all.extend_from_slice(&prev);
            actions.extend_from_slice(&q);
            if horizon >= 1 {
                all.extend_from_slice(&prev);
                actions.extend_from_slice(&q);
            }
        }
        let mut tau = 1;
        let mut settled = false;
        while tau < horizon {
            op.apply(&prev, &mut q, &mut cur);
            tau += 1;
            let mut same = true;
            let mut largest = 0.0f64;
            for x in 0..len {
                let d = cur[x] - prev[x];
                largest = largest.max(d.abs());
                if (d - step[x]).abs() > SETTLED * largest.max(1e-300) {
                    same = false;
                }
                step[x] = d;
            }
            std::mem::swap(&mut prev, &mut cur);
            if keep_all {
                all.extend_from_slice(&prev);
                actions.extend_from_slice(&q);
            }
            if same && tau > 2 {
                settled = true;
                break;
            }
        }
        let kept = tau.min(horizon);
        let mut action_step = vec![0.0; rows];
        if settled {
            if keep_all {
                // Q^{kept+1} from V^kept; later ones add M·increment per step.
                op.actions(&prev, &mut q, true);
                actions.extend_from_slice(&q);
                op.actions(&step, &mut action_step, false);
            }
        } else {
            step.iter_mut().for_each(|d| *d = 0.0);
        }
        let left = horizon.saturating_sub(kept) as f64;
        let last: Vec<f64> = prev.iter().zip(&step).map(|(v, d)| v + left * d).collect();
        let actions_kept = if keep_all && settled { kept + 1 } else { kept };
        Values {
            len,
            horizon,
            kept,
            step,
            last,
            all,
            blocks: op.blocks,
            slots: op.slots,
            observations: plan.observations,
            contexts: plan.contexts,
            rows,
            actions,
            actions_kept,
            action_step,
        }
    }

    /// The one-step map of `plan`: Q^τ = c + M V^{τ−1} as a sparse matrix over the (target
    /// state, observation class, destination) blocks of contexts the target can take, and V^τ
    /// as the action distribution's mean of Q^τ (an entering step stays: its V is Q(stay)).
    fn operator(&self, plan: &Plan) -> Operator {
        let n = plan.observations;
        let contexts = plan.contexts;
        let slots = plan.states + 1;
        let mut op = Operator {
            constant: Vec::new(),
            start: vec![0],
            column: Vec::new(),
            coefficient: Vec::new(),
            v_start: Vec::with_capacity(plan.len() + 1),
            v_row: Vec::new(),
            v_weight: Vec::new(),
            blocks: vec![u32::MAX; plan.states * n * slots],
            slots,
        };
        // The Q rows, one block of contexts per (j, o, destination) the target can take;
        // states the target cannot reach have none (V = 0 at no cost).
        for j in (0..plan.states).filter(|&j| plan.reachable[j]) {
            let s = plan.behaviour[j];
            for o in 0..n {
                let (_, takes) = &plan.actions[j * n + o];
                let destinations =
                    std::iter::once((j, false)).chain(takes.iter().map(|&(_, d)| (d, true)));
                for to in destinations {
                    let b = (j * n + o) * slots + slot(to);
                    if op.blocks[b] != u32::MAX {
                        continue;
                    }
                    op.blocks[b] = op.constant.len() as u32;
                    for c in 0..contexts {
                        let mut constant = 0.0;
                        for succ in self.successors(s, o, c) {
                            constant += succ.probability * succ.reward;
                            op.column.push(plan.index(
                                to.0,
                                to.1,
                                succ.observation as usize,
                                succ.context as usize,
                            ) as u32);
                            op.coefficient.push(succ.probability);
                        }
                        op.constant.push(constant);
                        op.start.push(op.column.len() as u32);
                    }
                }
            }
        }
        // The V rows in index order: x = ((j·2 + e)·n + o)·C + c.
        for x in 0..plan.len() {
            op.v_start.push(op.v_row.len() as u32);
            let c = x % contexts;
            let o = (x / contexts) % n;
            let e = (x / contexts / n) % 2;
            let j = x / contexts / n / 2;
            if !plan.reachable[j] {
                continue;
            }
            let row = |to: (usize, bool)| op.blocks[(j * n + o) * slots + slot(to)] + c as u32;
            let (stay, takes) = &plan.actions[j * n + o];
            let mut moves = vec![(row((j, false)), if e == 1 { 1.0 } else { *stay })];
            if e == 0 {
                moves.extend(takes.iter().map(|&(p, d)| (row((d, true)), p)));
            }
            for (r, p) in moves.into_iter().filter(|&(_, p)| p > 0.0) {
                op.v_row.push(r);
                op.v_weight.push(p);
            }
        }
        op.v_start.push(op.v_row.len() as u32);
        op
    }

    /// Q^τ(x, a) for x = (j, o, k), non-entering, and the target action leading to `to`: as
    /// the induction kept it, else from the stored values.
    #[inline]
    pub fn action_value(
        &self,
        plan: &Plan,
        values: &Values,
        tau: usize,
        x: (usize, usize, usize),
        to: (usize, bool),
    ) -> f64 {
        if tau < 2 {
            return 0.0;
        }
        if let Some(q) = values.action(tau, x, slot(to)) {
            return q;
        }
        let (j, o, k) = x;
        let next = values.at(tau - 1);
        self.continuation(plan, plan.behaviour[j], o, k, to, next)
    }
}

/// A destination's slot among a state's actions: stay, then enter each target state.
#[inline]
pub fn slot(to: (usize, bool)) -> usize {
    if to.1 {
        1 + to.0
    } else {
        0
    }
}

/// Relative change of the per-step increment below which the backward induction has settled.
/// At 10⁻¹⁰ the extrapolated rest of a 1,200-step horizon is off by less than 10⁻⁷ of the value.
const SETTLED: f64 = 1e-10;

/// The one-step map: Q = c + M V (sparse), then V = W Q (sparse).
struct Operator {
    /// Per Q row: c, and M's row as (column, coefficient) from `start`.
    constant: Vec<f64>,
    start: Vec<u32>,
    column: Vec<u32>,
    coefficient: Vec<f64>,
    /// Per V row: W's row as (Q row, weight) from `v_start`.
    v_start: Vec<u32>,
    v_row: Vec<u32>,
    v_weight: Vec<f64>,
    /// [(j·n + o)·slots + slot] → first Q row of the block (one row per context), or MAX.
    blocks: Vec<u32>,
    slots: usize,
}

impl Operator {
    fn rows(&self) -> usize {
        self.constant.len()
    }

    /// Q = c + M·from (`constant`), or M·from alone.
    #[inline]
    fn actions(&self, from: &[f64], q: &mut [f64], constant: bool) {
        for (r, out) in q.iter_mut().enumerate() {
            let (a, b) = (self.start[r] as usize, self.start[r + 1] as usize);
            let mut v = if constant { self.constant[r] } else { 0.0 };
            for (&c, &p) in self.column[a..b].iter().zip(&self.coefficient[a..b]) {
                v += p * from[c as usize];
            }
            *out = v;
        }
    }

    /// Q^τ into `q` and V^τ into `to`, from V^{τ−1} in `from`.
    #[inline]
    fn apply(&self, from: &[f64], q: &mut [f64], to: &mut [f64]) {
        self.actions(from, q, true);
        for (x, out) in to.iter_mut().enumerate() {
            let (a, b) = (self.v_start[x] as usize, self.v_start[x + 1] as usize);
            let mut v = 0.0;
            for (&r, &w) in self.v_row[a..b].iter().zip(&self.v_weight[a..b]) {
                v += w * q[r as usize];
            }
            *out = v;
        }
    }
}

/// V^τ of every model state.
#[derive(Clone, Debug, PartialEq)]
pub struct Values {
    len: usize,
    pub horizon: usize,
    /// The last τ the induction computed; beyond it V^τ = V^kept + (τ − kept)·step.
    kept: usize,
    /// The settled per-step increment (0 where the induction ran to the horizon).
    step: Vec<f64>,
    /// V^horizon.
    pub last: Vec<f64>,
    /// V^0 … V^kept, when kept: V^τ(x) at [τ·len + x].
    all: Vec<f64>,
    /// The Q blocks: [(j·n + o)·slots + slot] → first row, or MAX where the target cannot
    /// take that action (the plan's action distribution gives it no probability).
    blocks: Vec<u32>,
    slots: usize,
    observations: usize,
    contexts: usize,
    /// Q rows per τ.
    rows: usize,
    /// Q^0 … Q^actions_kept, when every τ is kept: Q^τ of row r at [τ·rows + r]; beyond,
    /// Q^τ adds `action_step` per step.
    actions: Vec<f64>,
    actions_kept: usize,
    action_step: Vec<f64>,
}

/// V^τ of one τ, read lazily: V^kept + extra·step.
#[derive(Clone, Copy)]
pub struct Row<'a> {
    base: &'a [f64],
    step: &'a [f64],
    extra: f64,
}

impl Row<'_> {
    /// V^τ(x).
    #[inline]
    pub fn get(&self, x: usize) -> f64 {
        let v = self.base[x];
        // Before the induction settled (every τ of a chain that never does) the increment is not
        // read at all.
        if self.extra == 0.0 {
            v
        } else {
            v + self.extra * self.step[x]
        }
    }
}

/// V^τ and Q^τ of one τ: the values read at every step with τ steps to go.
#[derive(Clone, Copy)]
pub struct ValuesAt<'a> {
    v: Row<'a>,
    q: Row<'a>,
}

impl ValuesAt<'_> {
    /// V^τ(x).
    #[inline]
    pub fn value(&self, x: usize) -> f64 {
        self.v.get(x)
    }

    /// Q^τ of Q row `row` ([`Values::action_block`] + context).
    #[inline]
    pub fn action(&self, row: usize) -> f64 {
        self.q.get(row)
    }
}

impl Values {
    /// Q^τ(x, a) for x = (j, o, k), non-entering, and the action leading to destination slot
    /// `slot` ([`slot`]), as the induction computed it; `None` where it was not kept (the plan
    /// gives that action no probability, or only V^horizon was kept).
    #[inline]
    pub fn action(&self, tau: usize, x: (usize, usize, usize), slot: usize) -> Option<f64> {
        let (j, o, k) = x;
        let block = self.action_block(j, o, slot)?;
        Some(self.action_row(tau, block + k))
    }

    /// The steps the backward induction ran before its increment settled (the horizon if it
    /// never did).
    pub fn settled_after(&self) -> usize {
        self.kept
    }

    /// V^τ (τ ≤ horizon; only τ = horizon where every τ was not kept).
    #[inline]
    pub fn at(&self, tau: usize) -> Row<'_> {
        if self.all.is_empty() {
            debug_assert_eq!(tau, self.horizon);
            return Row {
                base: &self.last,
                step: &self.step,
                extra: 0.0,
            };
        }
        let t = tau.min(self.kept);
        Row {
            base: &self.all[t * self.len..(t + 1) * self.len],
            step: &self.step,
            extra: (tau - t) as f64,
        }
    }

    /// The first Q row of the block of (target state j, observation class o, destination
    /// slot `slot`): the row of context k is that plus k. `None` where the target cannot take
    /// that action there, or only V^horizon was kept.
    #[inline]
    pub fn action_block(&self, j: usize, o: usize, slot: usize) -> Option<usize> {
        if self.actions.is_empty() {
            return None;
        }
        let block = *self
            .blocks
            .get((j * self.observations + o) * self.slots + slot)?;
        (block != u32::MAX).then_some(block as usize)
    }

    /// V^τ and Q^τ of one τ (≤ horizon), where every τ was kept.
    #[inline]
    pub fn slice(&self, tau: usize) -> Option<ValuesAt<'_>> {
        if self.all.is_empty() || self.actions.is_empty() {
            return None;
        }
        Some(ValuesAt {
            v: self.at(tau),
            q: self.actions_at(tau),
        })
    }

    /// Q^τ of every Q row, every τ kept.
    #[inline]
    fn actions_at(&self, tau: usize) -> Row<'_> {
        let t = tau.min(self.actions_kept);
        Row {
            base: &self.actions[t * self.rows..(t + 1) * self.rows],
            step: &self.action_step,
            extra: (tau - t) as f64,
        }
    }

    /// Whether only V^horizon was kept (no V^τ, no Q^τ).
    pub fn is_empty_table(&self) -> bool {
        self.all.is_empty()
    }

    /// Q^τ of Q row `row` (from [`Values::action_block`]).
    #[inline]
    pub fn action_row(&self, tau: usize, row: usize) -> f64 {
        self.actions_at(tau).get(row)
    }
}
