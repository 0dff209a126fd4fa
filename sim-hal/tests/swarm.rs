//! Swarm runs with the firmware's controller in the loop: determinism, the two device paths,
//! fault injection and the dump, on every mission.

use pfsm_shared::trace::{decode_all, Device, FaultKind, MissionKind, Record};
use pfsm_shared::{parse, Machine};
use sim_hal::devices::BusFaults;
use sim_hal::{
    record, replay, run, run_score, senses_read_by, Faults, Mission, Mode, Recording, RunConfig,
    RunOutcome, Senses,
};

const CANONICAL: &str = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12";
/// A machine that uses every device: neighbours, floor and light, attraction and repulsion.
const BUSY: &str = "--nstates 4 --s0 0 --rwm0 4 --n0 2 --n0x0 0 --c0x0 0 --p0x0 0.5 --n0x1 0 --c0x1 3 --p0x1 6 --w0x1 15.42 --s1 2 --n1 2 --n1x0 0 --c1x0 2 --p1x0 0.13 --n1x1 0 --c1x1 2 --p1x1 0.45 --s2 4 --att2 4.89 --n2 2 --n2x0 0 --c2x0 2 --p2x0 0.16 --n2x1 0 --c2x1 5 --p2x1 0.44 --s3 1 --n3 3 --n3x0 2 --c3x0 5 --p3x0 0.44 --n3x1 1 --c3x1 4 --p3x1 8 --w3x1 1.65 --n3x2 0 --c3x2 4 --p3x2 6 --w3x2 9.63";

fn machine(s: &str) -> Machine {
    parse(s).expect("valid machine")
}

fn config(mode: Mode, faults: Faults) -> RunConfig {
    config_of(MissionKind::Foraging, mode, faults)
}

fn config_of(mission: MissionKind, mode: Mode, faults: Faults) -> RunConfig {
    RunConfig {
        mission: Mission::of(mission),
        mode,
        faults,
    }
}

/// Every record of a dump, checking that it decodes without damage.
fn records(out: &RunOutcome) -> Vec<Record> {
    let mut all = Vec::new();
    let report = decode_all(&out.dump(), |r| all.push(r));
    assert!(report.is_clean(), "{report:?}");
    all
}

#[test]
fn dump_holds_every_robot_step_the_score_and_the_mission() {
    for kind in MissionKind::ALL {
        dump_holds_everything(kind);
    }
}

fn dump_holds_everything(kind: MissionKind) {
    let m = machine(CANONICAL);
    let out = run(&m, &RunConfig::new(Mission::of(kind)), 3, 11).unwrap();
    let recs = records(&out);
    let mut steps = vec![0u32; 20];
    let (mut headers, mut ends, mut runs, mut missions) = (0, 0, 0, 0);
    for r in &recs {
        match r {
            Record::Header(h) => {
                headers += 1;
                assert_eq!(h.run, 3);
                assert_eq!(h.machine, m);
                assert_eq!(h.seed, sim_hal::swarm::robot_seed(11, h.robot));
            }
            Record::Step { robot, index, .. } => {
                assert_eq!(*index, steps[*robot as usize]);
                steps[*robot as usize] += 1;
            }
            Record::End { end, .. } => {
                ends += 1;
                assert_eq!(end.steps, 1200);
            }
            Record::Run(run) => {
                runs += 1;
                assert_eq!(run.score, out.score());
                assert_eq!((run.run, run.robots, run.steps), (3, 20, 1200));
            }
            Record::Mission(record) => {
                missions += 1;
                assert_eq!(*record, Mission::of(kind).record());
                assert_eq!(record.mission, kind);
            }
            Record::Fault { .. } | Record::Overflow { .. } => panic!("no fault expected: {r:?}"),
        }
    }
    assert_eq!((headers, ends, runs, missions), (20, 20, 1, 1));
    assert!(steps.iter().all(|&s| s == 1200), "{steps:?}");
    match kind {
        MissionKind::Foraging => assert!(out.score() > 0.0, "the canonical machine delivers"),
        MissionKind::Aggregation => assert!(out.score() >= 0.0),
        MissionKind::GridExploration => assert!(out.score() < -86_328.0, "{}", out.score()),
    }
}

#[test]
fn same_seed_same_bytes_other_seed_other_bytes() {
    let m = machine(BUSY);
    let mut dumps = Vec::new();
    for kind in MissionKind::ALL {
        let c = RunConfig::new(Mission::of(kind));
        let a = run(&m, &c, 0, 5).unwrap();
        let b = run(&m, &c, 0, 5).unwrap();
        let other = run(&m, &c, 0, 6).unwrap();
        assert_eq!(a.dump(), b.dump(), "{kind}");
        assert_ne!(a.dump(), other.dump(), "{kind}");
        dumps.push(a.dump());
    }
    // The missions are different worlds: the same seed gives other runs.
    assert_ne!(dumps[0], dumps[1]);
    assert_ne!(dumps[1], dumps[2]);
}

#[test]
fn a_run_scored_alone_scores_as_the_whole_run() {
    // Exploration and stop on fixed chances: no light, floor or packets read.
    let blind = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 5 --p0x0 0.1 --s1 1 --n1 1 --n1x0 0 --c1x0 5 --p1x0 0.2";
    // Attraction left on a neighbour count: packets only.
    let social = "--nstates 2 --s0 4 --att0 3.2 --n0 1 --n0x0 0 --c0x0 4 --p0x0 3 --w0x0 2.5 --s1 0 --rwm1 20 --n1 1 --n1x0 0 --c1x0 5 --p1x0 0.05";
    let no = false;
    assert_eq!(
        senses_read_by(&machine(blind)),
        Senses {
            light: no,
            ground: no,
            packets: no
        }
    );
    assert_eq!(
        senses_read_by(&machine(social)),
        Senses {
            light: no,
            ground: no,
            packets: true
        }
    );
    assert_eq!(
        senses_read_by(&machine(CANONICAL)),
        Senses {
            light: true,
            ground: true,
            packets: no
        }
    );
    assert_eq!(senses_read_by(&machine(BUSY)), Senses::ALL);
    for kind in MissionKind::ALL {
        for (text, mode) in [
            (CANONICAL, Mode::Firmware),
            (BUSY, Mode::Direct),
            (blind, Mode::Firmware),
            (social, Mode::Direct),
        ] {
            let m = machine(text);
            let c = config_of(kind, mode, Faults::default());
            for seed in [1, 2] {
                let whole = run(&m, &c, 3, seed).unwrap();
                assert_eq!(
                    run_score(&m, &c, 3, seed).unwrap(),
                    whole.score(),
                    "{kind}, {mode:?}, seed {seed}"
                );
            }
        }
    }
    // Refused alike.
    let absent = Faults {
        absent_ground: vec![1],
        ..Faults::default()
    };
    assert_eq!(
        run_score(&machine(CANONICAL), &config(Mode::Direct, absent), 0, 1),
        Err(sim_hal::RunError::FaultsNeedFirmwareMode)
    );
}

#[test]
fn firmware_in_the_loop_and_direct_give_the_same_trace() {
    let cases = [
        (MissionKind::Foraging, CANONICAL, 1),
        (MissionKind::Foraging, BUSY, 2),
        (MissionKind::Aggregation, BUSY, 3),
        (MissionKind::GridExploration, BUSY, 3),
    ];
    for (kind, text, seed) in cases {
        let m = machine(text);
        let fw = run(
            &m,
            &config_of(kind, Mode::Firmware, Faults::default()),
            0,
            seed,
        )
        .unwrap();
        let direct = run(
            &m,
            &config_of(kind, Mode::Direct, Faults::default()),
            0,
            seed,
        )
        .unwrap();
        assert_eq!(fw.traces, direct.traces, "{kind}, seed {seed}");
        assert_eq!(fw.score(), direct.score());
        // The bus was really used: a ground read and a message check per step, two writes to send.
        let bus = fw.robots[0].bus;
        assert!(bus.transactions >= 4 * 1200, "{bus:?}");
        assert_eq!(direct.robots[0].bus.transactions, 0);
    }
    // Neighbours were heard through the range-and-bearing path.
    let fw = run(
        &machine(BUSY),
        &config(Mode::Firmware, Faults::default()),
        0,
        2,
    )
    .unwrap();
    let heard = records(&fw)
        .iter()
        .any(|r| matches!(r, Record::Step { step, .. } if step.observation.neighbours > 0));
    assert!(heard);
}

fn faults_of(recs: &[Record]) -> Vec<(u16, u32, Device, FaultKind)> {
    recs.iter()
        .filter_map(|r| match r {
            Record::Fault { robot, fault } => Some((*robot, fault.step, fault.device, fault.kind)),
            _ => None,
        })
        .collect()
}

#[test]
fn bus_faults_are_recorded_and_the_run_completes() {
    for kind in MissionKind::ALL {
        bus_faults_in(kind);
    }
}

fn bus_faults_in(kind: MissionKind) {
    let m = machine(BUSY);
    let faults = Faults {
        bus: BusFaults {
            nack_chance: 0.01,
            drop_chance: 0.01,
            corrupt_chance: 0.002,
        },
        absent_ground: vec![],
    };
    let c = config_of(kind, Mode::Firmware, faults);
    let out = run(&m, &c, 0, 9).unwrap();
    let recs = records(&out);
    let faults = faults_of(&recs);
    let has = |d: Device, k: FaultKind| faults.iter().any(|f| f.2 == d && f.3 == k);
    assert!(
        has(Device::GroundSensor, FaultKind::Nack) || has(Device::GroundSensor, FaultKind::Absent)
    );
    assert!(has(Device::GroundSensor, FaultKind::Bus));
    assert!(has(Device::RangeAndBearing, FaultKind::Nack));
    assert!(has(Device::RangeAndBearing, FaultKind::Bus));
    assert!(has(Device::RangeAndBearing, FaultKind::Recovered));
    // Every robot still logged every step.
    let steps = recs
        .iter()
        .filter(|r| matches!(r, Record::Step { .. }))
        .count();
    assert_eq!(steps, 20 * 1200);
    for r in &out.robots {
        assert!(
            r.faulted_steps > 0 && r.faulted_steps < 600,
            "{kind}: {r:?}"
        );
        assert!(
            r.bus.nacks > 0 && r.bus.drops > 0 && r.bus.corrupted_bytes > 0,
            "{r:?}"
        );
    }
    // Deterministic under faults too.
    assert_eq!(run(&m, &c, 0, 9).unwrap().dump(), out.dump());
}

#[test]
fn corrupted_range_and_bearing_data_is_a_bad_data_fault() {
    let faults = Faults {
        bus: BusFaults {
            corrupt_chance: 0.05,
            ..BusFaults::NONE
        },
        absent_ground: vec![],
    };
    let out = run(&machine(BUSY), &config(Mode::Firmware, faults), 0, 4).unwrap();
    let faults = faults_of(&records(&out));
    assert!(faults
        .iter()
        .any(|f| f.2 == Device::RangeAndBearing && f.3 == FaultKind::BadData));
}

#[test]
fn a_robot_without_ground_module_stands_still_and_says_so() {
    let faults = Faults {
        bus: BusFaults::NONE,
        absent_ground: vec![2, 7],
    };
    let out = run(&machine(CANONICAL), &config(Mode::Firmware, faults), 0, 1).unwrap();
    let faults = faults_of(&records(&out));
    assert_eq!(
        faults,
        vec![
            (2, 0, Device::GroundSensor, FaultKind::Absent),
            (7, 0, Device::GroundSensor, FaultKind::Absent)
        ]
    );
    assert_eq!(out.robots[2].faulted_steps, 1200);
    assert_eq!(out.robots[7].faulted_steps, 1200);
    assert_eq!(out.robots[3].faulted_steps, 0);
}

#[test]
fn bad_fault_settings_are_typed_errors() {
    let m = machine(CANONICAL);
    let bad = Faults {
        bus: BusFaults {
            nack_chance: 1.5,
            ..BusFaults::NONE
        },
        absent_ground: vec![],
    };
    assert!(matches!(
        run(&m, &config(Mode::Firmware, bad), 0, 1),
        Err(sim_hal::RunError::BadFaultChance(_))
    ));
    let absent = Faults {
        bus: BusFaults::NONE,
        absent_ground: vec![20],
    };
    assert!(matches!(
        run(&m, &config(Mode::Firmware, absent.clone()), 0, 1),
        Err(sim_hal::RunError::NoSuchRobot {
            robot: 20,
            robots: 20
        })
    ));
    assert_eq!(
        run(
            &m,
            &config(
                Mode::Direct,
                Faults {
                    absent_ground: vec![1],
                    ..absent
                }
            ),
            0,
            1
        ),
        Err(sim_hal::RunError::FaultsNeedFirmwareMode)
    );
}

#[test]
fn replaying_a_recording_gives_the_run_s_traces_without_the_world() {
    let faulty = Faults {
        bus: BusFaults {
            nack_chance: 0.01,
            drop_chance: 0.01,
            corrupt_chance: 0.002,
        },
        absent_ground: vec![3],
    };
    for (text, mode, faults) in [
        (CANONICAL, Mode::Firmware, Faults::default()),
        (BUSY, Mode::Firmware, faulty),
        (BUSY, Mode::Direct, Faults::default()),
    ] {
        let m = machine(text);
        let c = config(mode, faults);
        let (outcome, recording) = record(&m, &c, 4, 9).unwrap();
        assert_eq!(
            outcome,
            run(&m, &c, 4, 9).unwrap(),
            "recording changes the run"
        );
        assert_eq!(recording.steps.len(), 1200);
        assert!(recording.steps.iter().all(|r| r.len() == 20));
        let replayed = replay(&m, &c, 4, 9, &recording).unwrap();
        assert_eq!(replayed, outcome, "{mode:?}");
        // Another seed seeds the controllers otherwise: other traces from the same readings.
        assert_ne!(
            replay(&m, &c, 4, 10, &recording).unwrap().traces,
            outcome.traces
        );
    }
    let m = machine(CANONICAL);
    let c = config(Mode::Firmware, Faults::default());
    let (_, recording) = record(&m, &c, 0, 1).unwrap();
    let fewer = RunConfig {
        mission: Mission {
            robots: 19,
            ..Mission::foraging()
        },
        ..c
    };
    assert_eq!(
        replay(&m, &fewer, 0, 1, &recording),
        Err(sim_hal::RunError::RecordingMismatch {
            robots: 19,
            recorded: 20
        })
    );
    let none = RunConfig {
        mission: Mission {
            robots: 0,
            ..Mission::foraging()
        },
        ..fewer
    };
    assert!(matches!(
        replay(&m, &none, 0, 1, &Recording::default()),
        Err(sim_hal::RunError::Sim(sim_hal::SimError::Mission(_)))
    ));
}
