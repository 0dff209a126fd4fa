//! Per-robot, per-step rewards read from the traces and calibrated on each run's logged score.
//!
//! The mission's [`RewardDetector`] finds each robot's own reward events in its steps (foraging:
//! a black floor, later a white one: one object delivered). Detection is not perfect — the
//! reference model's floor reading can miss a short visit, or see one that did not count — so
//! per run the usable robots' events are scaled to the share of the score they stand for:
//! with N of the run's n robots usable, their rewards sum to F · N / n (all robots usable: to F).
//! Where the detector sees nothing the score can be attributed to:
//! - F = 0: every reward is 0 (events seen in a run that scored nothing are false);
//! - F > 0 but no event among the usable robots (or a mission whose reward no robot observes):
//!   each robot gets the terminal reward F / n at its last step, as the paper's estimators do.

use pfsm_shared::trace::Step;
use sim_hal::RewardDetector;

use crate::episode::Dataset;

/// How a run's rewards were set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Calibration {
    /// Detected events scaled so that they sum to the run's share of its score.
    Scaled,
    /// The run scored 0: every reward is 0.
    ZeroScore,
    /// The run scored but no event was detected: F / n at each robot's last step.
    Terminal,
}

/// What detection found in one run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunRewards {
    pub run: u32,
    /// The logged score F and swarm size n.
    pub score: f64,
    pub robots: u16,
    /// Usable episodes of the run (robots whose traces are complete).
    pub episodes: usize,
    /// Events detected among the usable robots.
    pub events: f64,
    /// What one detected event is worth (0 unless [`Calibration::Scaled`]).
    pub scale: f64,
    pub calibration: Calibration,
}

impl RunRewards {
    /// Events detected per unit of score among the usable robots, counted as if all n robots
    /// were usable (`None` for a run that scored 0).
    pub fn detection_rate(&self) -> Option<f64> {
        (self.score > 0.0 && self.episodes > 0)
            .then(|| self.events * f64::from(self.robots) / self.episodes as f64 / self.score)
    }
}

/// Every episode's rewards, in the data set's episode order.
#[derive(Clone, Debug, PartialEq)]
pub struct Rewards {
    pub detector: RewardDetector,
    /// Per episode, (step, reward) in step order.
    pub episodes: Vec<Vec<(u32, f64)>>,
    /// Per run (the data set's run order), what detection found.
    pub runs: Vec<RunRewards>,
}

impl Rewards {
    /// Detects and calibrates the rewards of every usable episode of `data`.
    pub fn detect(data: &Dataset, detector: RewardDetector) -> Rewards {
        let raw: Vec<Vec<(u32, f64)>> = data
            .episodes
            .iter()
            .map(|e| detector.events(&e.steps))
            .collect();
        let mut runs = Vec::with_capacity(data.runs.len());
        let mut episodes = Vec::with_capacity(raw.len());
        // Episodes are ordered by run, so each run's episodes are one stretch.
        let mut next = 0;
        for record in &data.runs {
            let start = next;
            while next < data.episodes.len() && data.episodes[next].run == record.run {
                next += 1;
            }
            let members = start..next;
            let events: f64 = raw[members.clone()]
                .iter()
                .flat_map(|e| e.iter().map(|&(_, r)| r))
                .sum();
            let used = members.len();
            let share = record.score * used as f64 / f64::from(record.robots.max(1));
            let (calibration, scale) = if record.score == 0.0 {
                (Calibration::ZeroScore, 0.0)
            } else if events > 0.0 && detector.observable() {
                (Calibration::Scaled, share / events)
            } else {
                (Calibration::Terminal, 0.0)
            };
            for e in members {
                episodes.push(match calibration {
                    Calibration::Scaled => raw[e].iter().map(|&(t, r)| (t, r * scale)).collect(),
                    Calibration::ZeroScore => Vec::new(),
                    Calibration::Terminal => {
                        let last = data.episodes[e].steps.len().saturating_sub(1) as u32;
                        vec![(last, data.episodes[e].reward())]
                    }
                });
            }
            runs.push(RunRewards {
                run: record.run,
                score: record.score,
                robots: record.robots,
                episodes: used,
                events,
                scale,
                calibration,
            });
        }
        // Episodes of runs without a run record cannot be loaded (they have no score), so every
        // episode belongs to one of the runs above.
        debug_assert_eq!(episodes.len(), data.episodes.len());
        Rewards {
            detector,
            episodes,
            runs,
        }
    }

    /// Events detected per unit of logged score over the runs that scored (`None` if none did).
    pub fn detection_rate(&self) -> Option<f64> {
        let scored: Vec<&RunRewards> = self.runs.iter().filter(|r| r.score > 0.0).collect();
        let score: f64 = scored.iter().map(|r| r.score).sum();
        let events: f64 = scored
            .iter()
            .filter(|r| r.episodes > 0)
            .map(|r| r.events * f64::from(r.robots) / r.episodes as f64)
            .sum();
        (score > 0.0).then(|| events / score)
    }

    /// Runs whose rewards fell back to the terminal F / n, and runs that scored 0.
    pub fn fallbacks(&self) -> (usize, usize) {
        let count = |c| self.runs.iter().filter(|r| r.calibration == c).count();
        (count(Calibration::Terminal), count(Calibration::ZeroScore))
    }
}

/// The detector's memory at every step of `steps` (after that step's floor is seen).
pub fn memories(detector: RewardDetector, steps: &[Step]) -> Vec<u8> {
    let mut out = Vec::with_capacity(steps.len());
    detector.memories_of(steps, &mut out);
    out
}
