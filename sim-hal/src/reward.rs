//! A mission's per-robot reward events, read from what a robot's own trace holds.
//!
//! The score of a run is the swarm's; off-policy estimators that weigh each decision need to
//! know which robot earned what, and when. Each mission says how its reward shows in the
//! ground readings a trace logs, as a tiny automaton: a memory (foraging: carrying an object or
//! not) advanced by each step's floor class, emitting a reward when the mission would score.
//! The estimators' world model uses the same automaton, so the memory is one of its
//! dimensions and its rewards are the model's.

use pfsm_shared::trace::Step;
use pfsm_shared::Ground;

use crate::mission::{Mission, ScoreRule};

/// How a mission's reward events are detected in a robot's trace.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RewardDetector {
    /// One object delivered when the floor has been black (a source) and later becomes white
    /// (the nest), as [`ScoreRule::Foraging`] scores it. Memory 1 = carrying.
    Deliveries,
    /// One unit for each step on a black floor, as [`ScoreRule::Aggregation`] scores a robot on
    /// its black target disc. No memory.
    BlackFloor,
    /// Nothing a robot observes shows the score: the reward is the run's F / n at the end.
    Terminal,
}

impl RewardDetector {
    /// Number of memory values (the automaton's states).
    pub const fn memories(self) -> usize {
        match self {
            RewardDetector::Deliveries => 2,
            RewardDetector::BlackFloor | RewardDetector::Terminal => 1,
        }
    }

    /// Whether rewards show step by step (false: only the run's score is known).
    pub const fn observable(self) -> bool {
        matches!(
            self,
            RewardDetector::Deliveries | RewardDetector::BlackFloor
        )
    }

    /// The memory after seeing `ground` with memory `memory`, and the reward earned there.
    #[inline]
    pub fn advance(self, memory: u8, ground: Ground) -> (u8, f64) {
        match self {
            RewardDetector::Deliveries => match ground {
                Ground::Black => (1, 0.0),
                Ground::White if memory == 1 => (0, 1.0),
                Ground::White => (0, 0.0),
                Ground::Gray => (memory, 0.0),
            },
            RewardDetector::BlackFloor => (0, f64::from(u8::from(ground == Ground::Black))),
            RewardDetector::Terminal => (0, 0.0),
        }
    }

    /// The memory at the first step, where `ground` is seen (nothing is earned there).
    pub fn initial(self, ground: Ground) -> u8 {
        self.advance(0, ground).0
    }

    /// The memory at every step of `steps` (after seeing that step's floor), into `out`.
    pub fn memories_of(self, steps: &[Step], out: &mut Vec<u8>) {
        out.clear();
        let mut memory = 0;
        for step in steps {
            memory = self.advance(memory, step.observation.ground).0;
            out.push(memory);
        }
    }

    /// The reward events of one robot's steps: (step index, amount), in step order.
    pub fn events(self, steps: &[Step]) -> Vec<(u32, f64)> {
        let mut out = Vec::new();
        let mut memory = 0;
        for (t, step) in steps.iter().enumerate() {
            let (next, reward) = self.advance(memory, step.observation.ground);
            memory = next;
            if reward != 0.0 {
                out.push((t as u32, reward));
            }
        }
        out
    }
}

impl Mission {
    /// How this mission's reward events show in a robot's trace.
    pub fn reward_detector(&self) -> RewardDetector {
        match self.score {
            ScoreRule::Foraging { .. } => RewardDetector::Deliveries,
            ScoreRule::Aggregation { .. } => RewardDetector::BlackFloor,
            ScoreRule::GridExploration { .. } => RewardDetector::Terminal,
        }
    }
}
