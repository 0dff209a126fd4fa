//! The traces condensed for estimating many targets: per episode, counts of distinct
//! (context, action) keys between the times the estimators need (first visits, episode ends).
//!
//! Observations are few (3 floor classes × a few neighbour counts), so an episode of 1200 steps
//! has a few dozen distinct keys. The log weight of any stretch of it is Σ count · (ln π − ln b)
//! over its keys, and a new target only needs ln π and ln b once per key: cost O(keys), not
//! O(steps).

use std::sync::OnceLock;

use pfsm_shared::trace::Step;
use pfsm_shared::{Action, Machine, MAX_STATES, MAX_TRANSITIONS};
use sim_hal::RewardDetector;

use super::decisions::{DecisionData, DecisionStep, StepOrder};
use super::likelihood::{
    ln_sum, same_destination, unsupported_action, Context, Likelihood, Unsupported,
};
use super::model::ObservationCounts;
use super::rewards::{memories, Rewards};
use super::target::Target;
use crate::episode::Dataset;

/// Slots of the dense context table: an entering context per state, then an evaluating one per
/// state, floor class and neighbour count.
const CONTEXT_SLOTS: usize = MAX_STATES + MAX_STATES * 3 * 256;
/// Stay and one action per transition.
const ACTIONS: usize = MAX_TRANSITIONS + 1;
const KEY_SLOTS: usize = CONTEXT_SLOTS * ACTIONS;

/// A step's context and its slot in the dense table (states are below [`MAX_STATES`]: the loader
/// checked them against the machine).
fn context_slot(step: &Step) -> (Context, usize) {
    let s = step.state as usize;
    if step.entering {
        (Context::Entering(step.state), s)
    } else {
        let o = step.observation;
        let slot = MAX_STATES + (s * 3 + o.ground as usize) * 256 + o.neighbours as usize;
        (Context::Evaluating(step.state, o), slot)
    }
}

/// A run of an episode's steps, from `start` up to the next segment's start.
#[derive(Clone, Debug, PartialEq)]
struct Segment {
    start: u32,
    /// Range into [`Evidence::counts`].
    counts: std::ops::Range<u32>,
}

/// What the estimators need of one episode.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeSummary {
    pub run: u32,
    pub robot: u16,
    /// G_T = F / n.
    pub reward: f64,
    /// Number of steps T.
    pub steps: u32,
    /// First step in each behaviour state (t_s).
    pub first_visit: [Option<u32>; MAX_STATES],
    /// Steps spent in each behaviour state (k_s).
    pub time_in: [u32; MAX_STATES],
    /// How often each transition fired.
    pub fired: [[u32; MAX_TRANSITIONS]; MAX_STATES],
    segments: Vec<Segment>,
}

/// Per-episode log weights under one target.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeWeights {
    /// ln ρ from the first visit of each behaviour state to the end (`None`: not visited).
    pub from_visit: [Option<f64>; MAX_STATES],
    /// ln π and ln b of the steps between consecutive [`Evidence::checkpoints`].
    pub intervals: Vec<(f64, f64)>,
}

/// The condensed traces of a data set.
#[derive(Clone, Debug, PartialEq)]
pub struct Evidence {
    pub behaviour: Machine,
    /// Firings name their destination only ([`Dataset::destination_firings`]).
    pub destination_firings: bool,
    /// Distinct contexts, with the (episode, step) of their first occurrence.
    contexts: Vec<(Context, usize, usize)>,
    /// Distinct (context, action) keys.
    keys: Vec<(Context, Action)>,
    /// (key, count) pairs of all segments.
    counts: Vec<(u32, u32)>,
    pub episodes: Vec<EpisodeSummary>,
    /// The distinct episode lengths, ascending: the times at which some episode's reward
    /// arrives, where per-decision estimators need every episode's cumulative weight.
    pub checkpoints: Vec<u32>,
    /// Swarm score and size of the runs, for the naive estimate and the scale F_e · n.
    pub mean_score: f64,
    pub mean_reward: f64,
    pub mean_robots: f64,
    /// Every run's score F and size n, in run order (episodes refer to runs by index).
    pub run_scores: Vec<(f64, u16)>,
    /// Per episode, the index of its run.
    pub run_of: Vec<usize>,
    /// Per-robot, per-step rewards and what their detection found.
    pub rewards: Rewards,
    /// The steps as the per-decision estimators read them.
    pub decisions: DecisionData,
    /// Observation transitions per behaviour state, for the model.
    pub observations: ObservationCounts,
    /// What the model and the doubly robust estimators compute for the behaviour itself, at
    /// each resolution (target-independent, so computed once).
    pub(crate) behaviour_terms: [OnceLock<Option<super::beyond::BehaviourTerms>>; 2],
    /// What [`super::stretch::visit_stretch`] needs of the data (target-independent, so computed
    /// once).
    stretch_basis: OnceLock<super::stretch::StretchBasis>,
    /// Behaviours run alone in the simulator, for the states a target stretches (`None`: the
    /// traces alone).
    pub world: Option<super::world::World>,
}

impl Evidence {
    /// Condenses the usable episodes of `data` (as the loader checked them: states and
    /// transitions exist in the machine), with the reward events of the data's mission.
    pub fn new(data: &Dataset) -> Evidence {
        Evidence::with_detector(data, data.reward_detector())
    }

    /// [`Evidence::new`] with the reward events of another mission.
    pub fn with_detector(data: &Dataset, detector: RewardDetector) -> Evidence {
        let rewards = Rewards::detect(data, detector);
        let run_index: std::collections::HashMap<u32, usize> = data
            .runs
            .iter()
            .enumerate()
            .map(|(i, r)| (r.run, i))
            .collect();
        let run_of: Vec<usize> = data
            .episodes
            .iter()
            .map(|e| run_index.get(&e.run).copied().unwrap_or(0))
            .collect();
        let kinds = data
            .machine
            .states()
            .iter()
            .map(|s| s.behaviour.id())
            .collect();
        let mut observations = ObservationCounts::new(detector, kinds, data.runs.len());
        // The decision steps, written straight into their step-order places.
        let lengths: Vec<usize> = data.episodes.iter().map(|e| e.steps.len()).collect();
        let order = StepOrder::new(&lengths);
        let mut decision_steps = order.slots(DecisionStep::EMPTY);
        let mut memory = Vec::new();
        let mut age = Vec::new();
        let mut checkpoints: Vec<u32> =
            data.episodes.iter().map(|e| e.steps.len() as u32).collect();
        checkpoints.sort_unstable();
        checkpoints.dedup();

        let mut contexts = Vec::new();
        let mut keys = Vec::new();
        // Dense lookup from a step's (context, action) slot to its key id: one array index per
        // step instead of hashing.
        let mut key_ids = vec![u32::MAX; KEY_SLOTS];
        let mut context_seen = vec![false; CONTEXT_SLOTS];
        let mut counts = Vec::new();
        let mut episodes = Vec::with_capacity(data.episodes.len());
        // Per key, the count in the current segment (dense scratch, reset per segment).
        let mut scratch: Vec<u32> = Vec::new();
        let mut touched: Vec<u32> = Vec::new();

        for (e, episode) in data.episodes.iter().enumerate() {
            memory.clear();
            memory.extend(memories(detector, &episode.steps));
            super::model::age_classes(&episode.steps, &mut age);
            observations.add(run_of[e], &episode.steps, &memory, &age);
            let mut first_visit = [None; MAX_STATES];
            let mut time_in = [0u32; MAX_STATES];
            let mut fired = [[0u32; MAX_TRANSITIONS]; MAX_STATES];
            for (t, step) in episode.steps.iter().enumerate() {
                let s = step.state as usize;
                first_visit[s].get_or_insert(t as u32);
                time_in[s] += 1;
                if let Some(k) = step.fired {
                    fired[s][k as usize] += 1;
                }
            }
            let len = episode.steps.len() as u32;
            let mut bounds: Vec<u32> = first_visit
                .iter()
                .flatten()
                .copied()
                .chain(checkpoints.iter().copied().filter(|&c| c < len))
                .collect();
            bounds.push(0);
            bounds.sort_unstable();
            bounds.dedup();

            let mut segments = Vec::with_capacity(bounds.len());
            for (i, &start) in bounds.iter().enumerate() {
                let end = bounds.get(i + 1).copied().unwrap_or(len);
                for t in start..end {
                    let step = &episode.steps[t as usize];
                    let (context, slot) = context_slot(step);
                    if !context_seen[slot] {
                        context_seen[slot] = true;
                        contexts.push((context, e, t as usize));
                    }
                    let action = step.fired.map_or(Action::Stay, Action::Take);
                    let key_slot = slot * ACTIONS + step.fired.map_or(0, |k| k as usize + 1);
                    if key_ids[key_slot] == u32::MAX {
                        key_ids[key_slot] = keys.len() as u32;
                        keys.push((context, action));
                        scratch.push(0);
                    }
                    let k = key_ids[key_slot];
                    decision_steps[order.index(e, t as usize)] = DecisionStep {
                        key: k,
                        state: step.state,
                        entering: step.entering,
                        memory: memory[t as usize],
                        age: age[t as usize],
                        observation: step.observation,
                        action: step.fired.map_or(0, |k| k + 1),
                    };
                    if scratch[k as usize] == 0 {
                        touched.push(k);
                    }
                    scratch[k as usize] += 1;
                }
                let from = counts.len() as u32;
                touched.sort_unstable();
                for &k in &touched {
                    counts.push((k, scratch[k as usize]));
                    scratch[k as usize] = 0;
                }
                touched.clear();
                segments.push(Segment {
                    start,
                    counts: from..counts.len() as u32,
                });
            }
            episodes.push(EpisodeSummary {
                run: episode.run,
                robot: episode.robot,
                reward: episode.reward(),
                steps: len,
                first_visit,
                time_in,
                fired,
                segments,
            });
        }
        let decisions = order.data(
            data.runs.len(),
            decision_steps,
            run_of
                .iter()
                .zip(&rewards.episodes)
                .map(|(&run, r)| (run, r.clone())),
        );
        Evidence {
            behaviour: data.machine.clone(),
            destination_firings: data.destination_firings,
            contexts,
            keys,
            counts,
            episodes,
            checkpoints,
            mean_score: data.mean_score(),
            mean_reward: data.mean_reward(),
            mean_robots: data.mean_robots(),
            run_scores: data.runs.iter().map(|r| (r.score, r.robots)).collect(),
            run_of,
            rewards,
            decisions,
            observations,
            behaviour_terms: Default::default(),
            stretch_basis: OnceLock::new(),
            world: None,
        }
    }

    /// The first step (in data-set order) where the target takes an action the behaviour
    /// cannot, if any.
    pub fn check_support(&self, target: &Target) -> Result<(), Unsupported> {
        for &(context, episode, step) in &self.contexts {
            let Context::Evaluating(state, observation) = context else {
                continue;
            };
            if let Some((action, probability)) =
                unsupported_action(&self.behaviour, target, state, observation)
            {
                let summary = &self.episodes[episode];
                return Err(Unsupported {
                    episode,
                    step,
                    run: summary.run,
                    robot: summary.robot,
                    state,
                    observation,
                    action,
                    probability,
                });
            }
        }
        Ok(())
    }

    /// The data's part of every target's visit stretch, computed on first use.
    pub fn stretch_basis(&self) -> &super::stretch::StretchBasis {
        self.stretch_basis
            .get_or_init(|| super::stretch::StretchBasis::new(self))
    }

    /// Every distinct context with the number of steps the data hold in it, in the order of
    /// their first occurrence.
    pub fn context_counts(&self) -> Vec<(Context, u64)> {
        let mut per_key = vec![0u64; self.keys.len()];
        for &(k, count) in &self.counts {
            per_key[k as usize] += u64::from(count);
        }
        let mut out: Vec<(Context, u64)> = Vec::new();
        let mut index = std::collections::HashMap::new();
        for (&(context, _), count) in self.keys.iter().zip(per_key) {
            let i = *index.entry(context).or_insert_with(|| {
                out.push((context, 0));
                out.len() - 1
            });
            out[i].1 += count;
        }
        out
    }

    /// Number of distinct (context, action) keys.
    pub fn keys_len(&self) -> usize {
        self.keys.len()
    }

    /// ln π and ln b of every key under `target`.
    pub fn key_probabilities(&self, target: &Target, likelihood: Likelihood) -> KeyProbabilities {
        let mut ln_pi = Vec::with_capacity(self.keys.len());
        let mut ln_b = Vec::with_capacity(self.keys.len());
        let mut ratio = Vec::with_capacity(self.keys.len());
        for &(context, action) in &self.keys {
            let (b, pi) = if self.destination_firings {
                let same = same_destination(&self.behaviour, context, action);
                (
                    ln_sum(
                        same.iter()
                            .map(|&a| likelihood.ln_behaviour(&self.behaviour, context, a)),
                    ),
                    ln_sum(
                        same.iter()
                            .map(|&a| likelihood.ln_target(target, context, a)),
                    ),
                )
            } else {
                (
                    likelihood.ln_behaviour(&self.behaviour, context, action),
                    likelihood.ln_target(target, context, action),
                )
            };
            ln_b.push(b);
            ln_pi.push(pi);
            // Equal probabilities give exactly 0, so an unchanged key weighs exactly 1.
            ratio.push(if pi == f64::NEG_INFINITY { pi } else { pi - b });
        }
        KeyProbabilities { ln_pi, ln_b, ratio }
    }

    /// Log weights of every episode under the key probabilities `p`.
    pub fn weights(&self, p: &KeyProbabilities) -> Vec<EpisodeWeights> {
        self.episodes
            .iter()
            .map(|episode| self.episode_weights(episode, p))
            .collect()
    }

    fn episode_weights(&self, episode: &EpisodeSummary, p: &KeyProbabilities) -> EpisodeWeights {
        // Log ratio of each segment, then suffix sums: ln ρ from segment i to the end.
        let n = episode.segments.len();
        let mut suffix = vec![0.0; n + 1];
        let mut intervals = Vec::new();
        let mut interval = (0.0, 0.0);
        for (i, segment) in episode.segments.iter().enumerate() {
            let mut ratio = 0.0;
            for &(k, count) in
                &self.counts[segment.counts.start as usize..segment.counts.end as usize]
            {
                let count = f64::from(count);
                let k = k as usize;
                ratio += count * p.ratio[k];
                interval.0 += count * p.ln_pi[k];
                interval.1 += count * p.ln_b[k];
            }
            suffix[i] = ratio;
            // Checkpoints (episode lengths) are segment bounds, so intervals are whole segments;
            // the episode's own length is a checkpoint and closes the last one.
            let end = episode
                .segments
                .get(i + 1)
                .map_or(episode.steps, |s| s.start);
            if self.checkpoints.binary_search(&end).is_ok() {
                intervals.push(interval);
                interval = (0.0, 0.0);
            }
        }
        for i in (0..n).rev() {
            suffix[i] += suffix[i + 1];
        }
        let mut from_visit = [None; MAX_STATES];
        for (s, visit) in episode.first_visit.iter().enumerate() {
            // First visits start segments, so the search always finds one.
            if let Some(Ok(i)) =
                visit.map(|t| episode.segments.binary_search_by_key(&t, |seg| seg.start))
            {
                from_visit[s] = Some(suffix[i]);
            }
        }
        EpisodeWeights {
            from_visit,
            intervals,
        }
    }
}

/// ln π, ln b and ln π − ln b of each key under one target.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyProbabilities {
    ln_pi: Vec<f64>,
    ln_b: Vec<f64>,
    ratio: Vec<f64>,
}

impl KeyProbabilities {
    /// ln π − ln b of every key (−∞ where π = 0).
    pub fn log_ratios(&self) -> &[f64] {
        &self.ratio
    }
}
