//! What each behaviour does over long visits, from outside the traces: every behaviour state of
//! the machine run alone by the whole swarm in the simulated arena of the data's mission.
//!
//! The traces of a machine that switches state every few steps show a behaviour only over short
//! visits ([`super::stretch`]). A target that keeps the robots in a state far longer asks the
//! model about motion the data never saw. These simulated runs of the behaviour alone are the
//! model's evidence there: for a state the target stretches by a factor f, the state's chain
//! joins the alone runs' counts with a share 1 − 1/f of the total (the share of the target's
//! steps in the state that lie beyond the data's visits, for geometric visits).
//!
//! This is knowledge the traces cannot give and the simulator can: an estimate that uses it
//! depends on the simulator's world being the robots' world.

use std::path::Path;

use pfsm_shared::{Machine, State};

use super::evidence::Evidence;
use super::model::ObservationCounts;
use super::stretch::VisitStretch;
use crate::episode::{Dataset, DatasetBuilder};

/// Where the model's knowledge of long visits comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum WorldSource {
    /// The traces, and each behaviour run alone in the simulated arena of the data's mission.
    #[default]
    Simulated,
    /// The traces alone.
    Traces,
}

impl WorldSource {
    /// The name on the command line and in the reproduction's outputs.
    pub fn name(self) -> &'static str {
        match self {
            WorldSource::Simulated => "simulated",
            WorldSource::Traces => "traces",
        }
    }
}

/// The seed of the first alone run (fixed: the same data give the same estimates).
pub const SEED: u64 = 0x57_4f_52_4c_44;

/// Simulated runs of each behaviour alone.
pub const RUNS: u32 = 4;
/// The largest share of a state's counts the alone runs may take.
pub const MAX_SHARE: f64 = 0.95;

/// Observation counts of every behaviour state of a machine, run alone.
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    /// Per behaviour state: the counts of a one-state machine running its behaviour.
    pub alone: Vec<ObservationCounts>,
}

/// Why the alone runs could not be simulated.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    #[error("behaviour state {state} alone: {why}")]
    Machine { state: usize, why: String },
    #[error("behaviour state {state} alone, run {run}: {why}")]
    Run { state: usize, run: u32, why: String },
}

impl World {
    /// The world `source` says, for `data` (`None` for the traces alone).
    pub fn of(data: &Dataset, source: WorldSource) -> Result<Option<World>, WorldError> {
        match source {
            WorldSource::Simulated => World::simulate(data, SEED).map(Some),
            WorldSource::Traces => Ok(None),
        }
    }

    /// Runs each behaviour state of `data`'s machine alone, [`RUNS`] runs from `seed`, with the
    /// data's mission at its defaults (its swarm size and run length taken from the data).
    pub fn simulate(data: &Dataset, seed: u64) -> Result<World, WorldError> {
        let mut mission = sim_hal::Mission::of(data.mission.mission);
        if let Some(run) = data.runs.first() {
            mission.robots = usize::from(run.robots);
        }
        if let Some(steps) = data.episodes.iter().map(|e| e.steps.len()).max() {
            mission.steps = steps as u32;
        }
        let config = sim_hal::RunConfig::new(mission);
        let detector = data.reward_detector();
        let mut alone = Vec::new();
        for (s, state) in data.machine.states().iter().enumerate() {
            let machine = Machine::new(&[State {
                behaviour: state.behaviour,
                transitions: Default::default(),
            }])
            .map_err(|e| WorldError::Machine {
                state: s,
                why: e.to_string(),
            })?;
            let mut builder = DatasetBuilder::new();
            for r in 0..RUNS {
                let run_seed = seed.wrapping_add(u64::from(r));
                let outcome =
                    sim_hal::run(&machine, &config, r, run_seed).map_err(|e| WorldError::Run {
                        state: s,
                        run: r,
                        why: format!("{e:?}"),
                    })?;
                builder
                    .add_bytes(Path::new(&format!("alone-{s}-{r}")), &outcome.dump())
                    .map_err(|e| WorldError::Run {
                        state: s,
                        run: r,
                        why: e.to_string(),
                    })?;
            }
            let dataset = builder.finish().map_err(|e| WorldError::Run {
                state: s,
                run: 0,
                why: e.to_string(),
            })?;
            alone.push(Evidence::with_detector(&dataset, detector).observations);
        }
        Ok(World { alone })
    }

    /// The data's counts with each stretched state joined by its alone runs' (see the module).
    pub fn join(
        &self,
        data: &ObservationCounts,
        stretches: &[VisitStretch],
    ) -> Option<ObservationCounts> {
        let joins = self.stretched(stretches);
        (!joins.is_empty()).then(|| data.joined(&joins))
    }

    /// The data's counts with every state the data never ran taken from its alone runs, and the
    /// stretched states joined as in [`World::join`]: for a target that reaches such a state.
    pub fn join_unexecuted(
        &self,
        data: &ObservationCounts,
        stretches: &[VisitStretch],
    ) -> Option<ObservationCounts> {
        let mut joins: Vec<(usize, &ObservationCounts, f64)> = (self.alone.iter().enumerate())
            .filter(|&(s, _)| data.executed.get(s) == Some(&0))
            .map(|(s, alone)| (s, alone, MAX_SHARE))
            .collect();
        if joins.is_empty() {
            return None;
        }
        joins.extend(self.stretched(stretches));
        Some(data.joined(&joins))
    }

    /// (state, its alone runs, their share 1 − 1/f) of every stretched state.
    fn stretched(&self, stretches: &[VisitStretch]) -> Vec<(usize, &ObservationCounts, f64)> {
        stretches
            .iter()
            .filter(|v| v.factor > 1.0)
            .filter_map(|v| {
                let s = v.state as usize;
                let share = (1.0 - 1.0 / v.factor).min(MAX_SHARE);
                Some((s, self.alone.get(s)?, share))
            })
            .collect()
    }
}
