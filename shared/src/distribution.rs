//! The exact distribution of what a state does at one step under AutoMoDe's semantics.
//!
//! Each step the outgoing transitions are tried in a fresh uniformly random order and the first one
//! whose condition fires is taken; on the step a state is entered nothing is tried. With firing
//! probabilities q_1..q_K (independent):
//! P(stay) = Π (1 − q_j) and P(take k) = q_k · E_order[Π_{j before k} (1 − q_j)].
//! The expectation is computed over subsets: the set of transitions tried before k is a subset S of
//! the others with probability |S|! (K − 1 − |S|)! / K!.

use serde::{Deserialize, Serialize};

use crate::machine::{State, MAX_TRANSITIONS};
use crate::observation::{firing_probability, Observation};

/// What a state does at one step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Action {
    /// No transition fired.
    Stay,
    /// Transition number k (in the state's written order) fired.
    Take(u8),
}

/// P(stay) and P(take k) for one state at one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransitionDistribution {
    pub stay: f64,
    /// Entries beyond `len` are 0.
    pub take: [f64; MAX_TRANSITIONS],
    pub len: usize,
}

impl TransitionDistribution {
    /// The distribution of an entering step (or a state without transitions): stay for sure.
    pub const STAY: TransitionDistribution = TransitionDistribution {
        stay: 1.0,
        take: [0.0; MAX_TRANSITIONS],
        len: 0,
    };

    /// Exact distribution for firing probabilities `q` (at most [`MAX_TRANSITIONS`] of them).
    pub fn from_firing(q: &[f64]) -> TransitionDistribution {
        let k = q.len().min(MAX_TRANSITIONS);
        let q = &q[..k];
        let mut take = [0.0; MAX_TRANSITIONS];
        let mut stay = 1.0;
        for &qj in q {
            stay *= 1.0 - qj;
        }
        // Weight of a preceding subset of size s: s! (K-1-s)! / K!.
        let mut factorial = [1.0f64; MAX_TRANSITIONS + 1];
        for i in 1..=MAX_TRANSITIONS {
            factorial[i] = factorial[i - 1] * i as f64;
        }
        for (i, &qi) in q.iter().enumerate() {
            if qi == 0.0 {
                continue;
            }
            let others = (0..k).filter(|&j| j != i);
            let mut others_q = [0.0; MAX_TRANSITIONS];
            let mut m = 0;
            for j in others {
                others_q[m] = q[j];
                m += 1;
            }
            let mut expectation = 0.0;
            for subset in 0u32..(1 << m) {
                let size = subset.count_ones() as usize;
                let mut product = 1.0;
                for (b, &qj) in others_q[..m].iter().enumerate() {
                    if subset & (1 << b) != 0 {
                        product *= 1.0 - qj;
                    }
                }
                expectation += product * factorial[size] * factorial[m - size] / factorial[k];
            }
            take[i] = qi * expectation;
        }
        TransitionDistribution { stay, take, len: k }
    }

    /// Distribution of `state` at a step with `observation`; `entering` steps never transition.
    pub fn of_state(
        state: &State,
        observation: Observation,
        entering: bool,
    ) -> TransitionDistribution {
        if entering || state.transitions.is_empty() {
            return TransitionDistribution::STAY;
        }
        let mut q = [0.0; MAX_TRANSITIONS];
        for (i, t) in state.transitions.iter().enumerate() {
            q[i] = firing_probability(&t.condition, observation);
        }
        TransitionDistribution::from_firing(&q[..state.transitions.len()])
    }

    /// Probability of `action` (0 for a transition the state does not have).
    pub fn probability(&self, action: Action) -> f64 {
        match action {
            Action::Stay => self.stay,
            Action::Take(k) if (k as usize) < self.len => self.take[k as usize],
            Action::Take(_) => 0.0,
        }
    }

    /// The transitions' probabilities, in order.
    pub fn takes(&self) -> &[f64] {
        &self.take[..self.len]
    }

    /// The action a uniform draw `u` ∈ [0, 1) picks by inversion: transition k for `u` in its
    /// slice of the cumulative probabilities (transitions in order), staying above them. For
    /// simulating a machine's steps from its exact distribution.
    pub fn action_at(&self, u: f64) -> Action {
        let mut below = 0.0;
        for (k, &p) in self.takes().iter().enumerate() {
            below += p;
            if u < below {
                return Action::Take(k as u8);
            }
        }
        Action::Stay
    }
}
