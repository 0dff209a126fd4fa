//! `manifest.json`: what a folder of run dumps holds and how it was made.
//!
//! Simulation campaigns (`pfsm simulate --out`, the reproduction's and design's folders) and
//! imports (`pfsm import`) write the same document, so every reader sees one shape: the mission
//! and its settings, the machines with their score summaries, and one entry per run naming its
//! dump. The fields are documented in `docs/trace-format.md` ("The manifest").

use serde::{Deserialize, Serialize};

use crate::campaign::{RunResult, Summary};

/// The manifest of a folder of run dumps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The mission's name (`foraging`, `aggregation`, `grid-exploration`).
    pub mission: String,
    /// Range-and-bearing range of the simulated robots in metres (campaigns only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rab_range_m: Option<f32>,
    /// The light's intensity, 0 when the mission has none (campaigns only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub light_intensity: Option<f32>,
    pub robots: usize,
    pub steps: u32,
    pub control_period_ms: u16,
    /// `firmware`, `direct`, or `import-<format>` for imported traces.
    pub mode: String,
    /// The injected faults (campaigns only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub faults: Option<FaultRates>,
    /// The campaign's seed; `null` for imports (each run keeps its own).
    pub seed: Option<u64>,
    pub runs_per_machine: usize,
    /// How each run's seed follows from the campaign's, in words.
    pub seed_rule: String,
    /// `destination` when the firings name their destination only (imported AutoMoDe traces).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub firings: Option<String>,
    /// The files the runs were imported from, in order, with how many runs each gave.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sources: Vec<Source>,
    pub machines: Vec<MachineEntry>,
    pub runs: Vec<RunEntry>,
}

/// The fault injection of a campaign.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaultRates {
    pub nack_chance: f64,
    pub drop_chance: f64,
    pub corrupt_chance: f64,
    /// Robots whose ground sensor is absent.
    pub absent_ground: Vec<u16>,
}

/// One machine of the folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MachineEntry {
    pub index: usize,
    /// Its AutoMoDe string.
    pub machine: String,
    /// Its runs' scores; `null` when it has none.
    pub summary: Option<Summary>,
}

/// One imported file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Source {
    pub file: String,
    pub runs: usize,
}

/// One run of the folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunEntry {
    pub run: u32,
    /// Index into `machines`.
    pub machine: usize,
    /// The run's seed; `null` when an imported run's source did not print it.
    pub seed: Option<u64>,
    pub score: f64,
    /// Robot-steps on which some device failed.
    pub faulted_steps: u64,
    /// Trace frames lost to full queues.
    pub dropped_frames: u64,
    /// The dump's file name inside the folder, if one was written.
    pub file: Option<String>,
}

impl From<&RunResult> for RunEntry {
    fn from(r: &RunResult) -> Self {
        RunEntry {
            run: r.run,
            machine: r.machine,
            seed: Some(r.seed),
            score: r.score,
            faulted_steps: r.faulted_steps,
            dropped_frames: r.dropped_frames,
            file: r.file.clone(),
        }
    }
}

/// The one field readers of an import's manifest need, read leniently: a manifest of any
/// version, or with other fields, still says how its firings are recorded.
#[derive(Deserialize)]
pub(crate) struct FiringsOnly {
    #[serde(default)]
    pub firings: Option<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_and_omits_what_a_campaign_lacks() {
        let m = Manifest {
            mission: "foraging".into(),
            rab_range_m: None,
            light_intensity: None,
            robots: 20,
            steps: 1200,
            control_period_ms: 100,
            mode: "import-automode".into(),
            faults: None,
            seed: None,
            runs_per_machine: 1,
            seed_rule: "each run's own".into(),
            firings: Some("destination".into()),
            sources: vec![Source {
                file: "a, \"b\".txt".into(),
                runs: 1,
            }],
            machines: vec![MachineEntry {
                index: 0,
                machine: "--nstates 1 --s0 0".into(),
                summary: None,
            }],
            runs: vec![RunEntry {
                run: 0,
                machine: 0,
                seed: None,
                score: 3.5,
                faulted_steps: 0,
                dropped_frames: 0,
                file: Some("run-000000.bin".into()),
            }],
        };
        let text = serde_json::to_string(&m).unwrap();
        assert!(!text.contains("rab_range_m") && !text.contains("faults"));
        assert!(text.contains("\"seed\":null"));
        assert_eq!(serde_json::from_str::<Manifest>(&text).unwrap(), m);
        let f: FiringsOnly = serde_json::from_str(&text).unwrap();
        assert_eq!(f.firings.as_deref(), Some("destination"));
    }
}
