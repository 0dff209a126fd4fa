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
        // Per run: its usable episodes and their events (episodes need not be in run order).
        let index: std::collections::HashMap<u32, usize> = data
            .runs
            .iter()
            .enumerate()
            .map(|(i, r)| (r.run, i))
            .collect();
        let mut members = vec![0usize; data.runs.len()];
        let mut events = vec![0.0f64; data.runs.len()];
        for (e, episode) in data.episodes.iter().enumerate() {
            if let Some(&i) = index.get(&episode.run) {
                members[i] += 1;
                events[i] += raw[e].iter().map(|&(_, r)| r).sum::<f64>();
            }
        }
        let runs: Vec<RunRewards> = data
            .runs
            .iter()
            .enumerate()
            .map(|(i, record)| {
                let share = record.score * members[i] as f64 / f64::from(record.robots.max(1));
                let (calibration, scale) = if record.score == 0.0 {
                    (Calibration::ZeroScore, 0.0)
                } else if events[i] > 0.0 && detector.observable() {
                    (Calibration::Scaled, share / events[i])
                } else {
                    (Calibration::Terminal, 0.0)
                };
                RunRewards {
                    run: record.run,
                    score: record.score,
                    robots: record.robots,
                    episodes: members[i],
                    events: events[i],
                    scale,
                    calibration,
                }
            })
            .collect();
        // An episode without a run record cannot be loaded (it has no score); one given anyway
        // gets no reward.
        let episodes = data
            .episodes
            .iter()
            .zip(&raw)
            .map(|(episode, raw)| {
                let Some(run) = index.get(&episode.run).map(|&i| &runs[i]) else {
                    return Vec::new();
                };
                match run.calibration {
                    Calibration::Scaled => raw.iter().map(|&(t, r)| (t, r * run.scale)).collect(),
                    Calibration::ZeroScore => Vec::new(),
                    Calibration::Terminal => {
                        let last = episode.steps.len().saturating_sub(1) as u32;
                        vec![(last, episode.reward())]
                    }
                }
            })
            .collect();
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
