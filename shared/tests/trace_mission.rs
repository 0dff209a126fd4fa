//! The mission record (tag 6): written after the run record, read back exactly; bad settings
//! are malformed; a dump without one still decodes as before.

use pfsm_shared::trace::{
    decode_all, encode_mission, encode_run, MissionKind, MissionRecord, Record, RunRecord,
    MAX_FRAME, SWARM,
};

const AGGREGATION: MissionRecord = MissionRecord {
    mission: MissionKind::Aggregation,
    rab_range: 0.5,
    light_intensity: 5.0,
    wheel_noise: 0.05,
    proximity_noise: 0.05,
    light_noise: 0.05,
    ground_noise: 0.05,
    packet_loss: 0.85,
};

fn frames(mission: &MissionRecord) -> Vec<u8> {
    let mut out = Vec::new();
    let mut frame = [0u8; MAX_FRAME];
    let run = RunRecord {
        run: 4,
        score: -139_432.43,
        robots: 20,
        steps: 1200,
    };
    let n = encode_run(&run, 0, &mut frame).unwrap();
    out.extend_from_slice(&frame[..n]);
    let n = encode_mission(mission, 1, &mut frame).unwrap();
    out.extend_from_slice(&frame[..n]);
    out
}

#[test]
fn every_mission_round_trips_after_the_run_record() {
    for kind in MissionKind::ALL {
        let mission = MissionRecord {
            mission: kind,
            ..AGGREGATION
        };
        let mut records = Vec::new();
        let report = decode_all(&frames(&mission), |r| records.push(r));
        assert!(report.is_clean(), "{report:?}");
        assert_eq!(records.len(), 2);
        assert!(matches!(records[0], Record::Run(r) if r.score == -139_432.43));
        assert_eq!(records[1], Record::Mission(mission));
        assert_eq!(records[1].robot(), SWARM);
        assert_eq!(MissionKind::from_name(kind.name()), Some(kind));
        assert_eq!(MissionKind::from_code(kind.code()), Some(kind));
    }
    assert_eq!(MissionKind::from_code(3), None);
    assert_eq!(MissionKind::from_name("Foraging"), None);
}

#[test]
fn impossible_settings_are_malformed() {
    for bad in [
        MissionRecord {
            packet_loss: 1.5,
            ..AGGREGATION
        },
        MissionRecord {
            rab_range: f32::NAN,
            ..AGGREGATION
        },
        MissionRecord {
            light_noise: -0.1,
            ..AGGREGATION
        },
    ] {
        let mut records = Vec::new();
        let report = decode_all(&frames(&bad), |r| records.push(r));
        assert_eq!(report.malformed, 1, "{bad:?}");
        assert_eq!(records.len(), 1, "the run record is still read");
    }
}
