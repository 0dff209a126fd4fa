//! Simulation campaigns: the same seed gives the same dumps and manifest whatever the thread
//! count, the dumps decode into the runs the manifest lists, and every mission's dumps say which
//! mission they are (a data set mixing missions is refused).

use std::path::{Path, PathBuf};

use pfsm_host::campaign::{dump_name, Campaign, MANIFEST};
use pfsm_host::episode::{DatasetBuilder, LoadError};
use pfsm_shared::trace::{decode_all, MissionKind, Record};
use pfsm_shared::{parse, Machine};
use sim_hal::{Mission, RunConfig};

fn foraging_machines() -> Vec<Machine> {
    machines_of("foraging")
}

/// The AutoMoDe machines designed for a mission (`foraging`, `aggregation`, `gridexploration`).
fn machines_of(mission: &str) -> Vec<Machine> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!(
        "../data/automode-fsms/exp1_fsm_epuck_{mission}.txt"
    ));
    std::fs::read_to_string(path)
        .expect("repo copy of the AutoMoDe machines")
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| parse(l).expect("valid machine"))
        .collect()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pfsm-sim-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn campaign() -> Campaign {
    Campaign {
        machines: foraging_machines()[..3].to_vec(),
        runs: 3,
        seed: 40,
        config: RunConfig::new(Mission {
            steps: 600,
            ..Mission::foraging()
        }),
    }
}

#[test]
fn one_or_two_threads_same_bytes() {
    let c = campaign();
    let (a, b) = (scratch("one"), scratch("two"));
    let ra = c.run(1, Some(&a), &|| {}).unwrap();
    let rb = c.run(2, Some(&b), &|| {}).unwrap();
    assert_eq!(ra, rb);
    assert_eq!(ra.len(), 9);
    for r in &ra {
        let name = r.file.as_deref().unwrap();
        assert_eq!(name, dump_name(r.run));
        let (x, y) = (
            std::fs::read(a.join(name)).unwrap(),
            std::fs::read(b.join(name)).unwrap(),
        );
        assert!(!x.is_empty());
        assert_eq!(x, y, "{name}");
    }
    assert_eq!(
        std::fs::read(a.join(MANIFEST)).unwrap(),
        std::fs::read(b.join(MANIFEST)).unwrap()
    );
    // Without an output directory: the same scores, no files.
    let rc = c.run(2, None, &|| {}).unwrap();
    assert!(rc.iter().all(|r| r.file.is_none()));
    assert_eq!(
        rc.iter().map(|r| r.score).collect::<Vec<_>>(),
        ra.iter().map(|r| r.score).collect::<Vec<_>>()
    );
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn dumps_carry_the_manifest_runs() {
    let c = campaign();
    let dir = scratch("manifest");
    let results = c.run(2, Some(&dir), &|| {}).unwrap();
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join(MANIFEST)).unwrap()).unwrap();
    let runs = manifest["runs"].as_array().unwrap();
    assert_eq!(runs.len(), results.len());
    for (entry, r) in runs.iter().zip(&results) {
        assert_eq!(entry["score"].as_f64().unwrap(), r.score);
        assert_eq!(entry["seed"].as_u64().unwrap(), r.seed);
        let bytes = std::fs::read(dir.join(entry["file"].as_str().unwrap())).unwrap();
        let mut run_records = Vec::new();
        let mut headers = Vec::new();
        let report = decode_all(&bytes, |rec| match rec {
            Record::Run(run) => run_records.push(run),
            Record::Header(h) => headers.push(h),
            _ => {}
        });
        assert!(report.is_clean(), "{report:?}");
        assert_eq!(run_records.len(), 1);
        assert_eq!(run_records[0].score, r.score);
        assert_eq!(run_records[0].run, r.run);
        assert_eq!(headers.len(), 20);
        assert!(headers
            .iter()
            .all(|h| h.machine == c.machines[r.machine] && h.run == r.run));
    }
    // Machines share seeds run by run (common random numbers).
    assert_eq!(results[0].seed, results[3].seed);
    assert_eq!(manifest["machines"].as_array().unwrap().len(), 3);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Each mission's dumps: its own machines, its mission record in every dump and in the manifest,
/// read back by the loader with the mission's reward detector; mixing two missions is refused.
#[test]
fn every_mission_s_dumps_say_which_mission_they_are() {
    let mut dirs = Vec::new();
    for (kind, file) in [
        (MissionKind::Foraging, "foraging"),
        (MissionKind::Aggregation, "aggregation"),
        (MissionKind::GridExploration, "gridexploration"),
    ] {
        let c = Campaign {
            machines: machines_of(file)[..1].to_vec(),
            runs: 2,
            seed: 7,
            config: RunConfig::new(Mission {
                steps: 300,
                ..Mission::of(kind)
            }),
        };
        let dir = scratch(kind.name());
        let results = c.run(2, Some(&dir), &|| {}).unwrap();
        let manifest: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join(MANIFEST)).unwrap()).unwrap();
        assert_eq!(manifest["mission"], kind.name());
        let mut data = DatasetBuilder::new();
        for r in &results {
            let path = dir.join(r.file.as_deref().unwrap());
            let bytes = std::fs::read(&path).unwrap();
            let mut missions = Vec::new();
            decode_all(&bytes, |rec| {
                if let Record::Mission(m) = rec {
                    missions.push(m);
                }
            });
            assert_eq!(missions, vec![Mission::of(kind).record()]);
            data.add_file(&path).unwrap();
        }
        let data = data.finish().unwrap();
        assert_eq!(data.mission.mission, kind);
        assert_eq!(data.reward_detector(), Mission::of(kind).reward_detector());
        // No grid run beats its unreachable cells (12 × (0 + … + 299) / 100 = 5,382).
        if kind == MissionKind::GridExploration {
            let bound = -c.config.mission.unreachable_cost();
            assert!(results.iter().all(|r| r.score <= bound), "{results:?}");
        }
        dirs.push(dir);
    }
    // A foraging dump and an aggregation dump in one data set.
    let mut mixed = DatasetBuilder::new();
    mixed.add_file(&dirs[0].join(dump_name(0))).unwrap();
    let err = mixed.add_file(&dirs[1].join(dump_name(0))).unwrap_err();
    assert!(matches!(err, LoadError::MissionMismatch { .. }), "{err:?}");
    let message = err.to_string();
    assert!(
        message.contains("a run of the aggregation mission")
            && message.contains("the foraging mission"),
        "{message}"
    );
    for dir in dirs {
        let _ = std::fs::remove_dir_all(&dir);
    }
}
