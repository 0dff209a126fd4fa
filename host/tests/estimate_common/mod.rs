//! Hand-written traces for the estimator tests: steps built from what the robot saw and which
//! transition fired, so the state sequence always follows the machine.

#![allow(dead_code)]

use std::path::Path;

use pfsm_host::episode::{Dataset, DatasetBuilder, LoadError};
use pfsm_host::estimate::{Modification, Target};
use pfsm_shared::trace::{encode_run, End, Header, RunRecord, Step, TraceWriter, FORMAT_VERSION};
use pfsm_shared::{parse, Action, Ground, Machine, Observation, TransitionDistribution};

/// S0 Exploration → S1 on a black floor with β = 0.5; S1 Phototaxis → S0 on white with β = 0.25.
pub const TWO_STATES: &str = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.5 \
     --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.25";

/// A four-state machine from the AutoMoDe foraging results (attraction, neighbour conditions).
pub const FOUR_STATES: &str = "--nstates 4 --s0 0 --rwm0 4 --n0 2 --n0x0 0 --c0x0 0 --p0x0 0.5 \
    --n0x1 0 --c0x1 3 --p0x1 6 --w0x1 15.42 --s1 2 --n1 2 --n1x0 0 --c1x0 2 --p1x0 0.13 \
    --n1x1 0 --c1x1 2 --p1x1 0.45 --s2 4 --att2 4.89 --n2 2 --n2x0 0 --c2x0 2 --p2x0 0.16 \
    --n2x1 0 --c2x1 5 --p2x1 0.44 --s3 1 --n3 3 --n3x0 2 --c3x0 5 --p3x0 0.44 --n3x1 1 \
    --c3x1 4 --p3x1 8 --w3x1 1.65 --n3x2 0 --c3x2 4 --p3x2 6 --w3x2 9.63";

pub fn machine(text: &str) -> Machine {
    parse(text).unwrap()
}

/// Steps from (floor, neighbours, fired) per step: step 0 enters state 0, a fired transition
/// makes the next step enter its destination.
pub fn steps(machine: &Machine, spec: &[(Ground, u8, Option<u8>)]) -> Vec<Step> {
    let mut out = Vec::new();
    let mut state = 0u8;
    let mut entering = true;
    for &(ground, neighbours, fired) in spec {
        out.push(Step {
            state,
            entering,
            observation: Observation { ground, neighbours },
            fired,
        });
        match fired {
            Some(k) => {
                state = machine.states()[state as usize].transitions[k as usize].destination;
                entering = true;
            }
            None => entering = false,
        }
    }
    out
}

/// `len` steps sampled from `machine` under AutoMoDe's semantics: each step's observation from
/// `observe`, then its action by inversion of one `uniform` draw in [0, 1).
pub fn follow<R>(
    machine: &Machine,
    len: usize,
    rng: &mut R,
    mut observe: impl FnMut(&mut R) -> Observation,
    mut uniform: impl FnMut(&mut R) -> f64,
) -> Vec<Step> {
    let mut out = Vec::with_capacity(len);
    let (mut state, mut entering) = (0u8, true);
    for _ in 0..len {
        let observation = observe(rng);
        let s = &machine.states()[state as usize];
        let d = TransitionDistribution::of_state(s, observation, entering);
        let fired = match d.action_at(uniform(rng)) {
            Action::Take(k) => Some(k),
            Action::Stay => None,
        };
        debug_assert!(d.probability(fired.map_or(Action::Stay, Action::Take)) > 0.0);
        out.push(Step {
            state,
            entering,
            observation,
            fired,
        });
        match fired {
            Some(k) => {
                state = s.transitions[k as usize].destination;
                entering = true;
            }
            None => entering = false,
        }
    }
    out
}

/// The target that removes `state` from `machine`, with no parameter set.
pub fn removal(machine: &Machine, state: u8) -> Target {
    Target::new(
        machine,
        &Modification::RemoveState {
            state,
            settings: vec![],
        },
    )
    .unwrap()
}

/// Floor-only spec: no neighbours.
pub fn floor(machine: &Machine, spec: &[(Ground, Option<u8>)]) -> Vec<Step> {
    let full: Vec<_> = spec.iter().map(|&(g, f)| (g, 0, f)).collect();
    steps(machine, &full)
}

/// What a frame holds, for tests that damage dumps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Header,
    Steps,
    End,
    Run,
}

/// The frames of a complete run dump, written with the trace format's writer: each robot's
/// header, steps and end, then the run record. Each frame ends with its 0x00 delimiter.
pub fn frames(
    machine: &Machine,
    run: u32,
    score: f64,
    robots: &[Vec<Step>],
) -> Vec<(Option<u16>, Kind, Vec<u8>)> {
    let mut out = Vec::new();
    let mut buf = vec![0u8; 4096];
    for (r, steps) in robots.iter().enumerate() {
        let robot = r as u16;
        let mut w = TraceWriter::new(robot).unwrap();
        let header = Header {
            version: FORMAT_VERSION,
            robot,
            run,
            seed: u64::from(run) * 1000 + u64::from(robot),
            machine: machine.clone(),
            control_period_ms: 100,
        };
        let n = w.header(&header, &mut buf).unwrap();
        out.push((Some(robot), Kind::Header, buf[..n].to_vec()));
        for s in steps {
            if let Some(n) = w.step(s, &mut buf).unwrap() {
                out.push((Some(robot), Kind::Steps, buf[..n].to_vec()));
            }
        }
        let n = w.flush(&mut buf).unwrap();
        if n > 0 {
            out.push((Some(robot), Kind::Steps, buf[..n].to_vec()));
        }
        let end = End {
            steps: steps.len() as u32,
        };
        let n = w.end(&end, &mut buf).unwrap();
        out.push((Some(robot), Kind::End, buf[..n].to_vec()));
    }
    let record = RunRecord {
        run,
        score,
        robots: robots.len() as u16,
        steps: robots.first().map_or(0, |s| s.len() as u32),
    };
    let n = encode_run(&record, 0, &mut buf).unwrap();
    out.push((None, Kind::Run, buf[..n].to_vec()));
    out
}

/// Joins frames into dump bytes.
pub fn join(frames: &[(Option<u16>, Kind, Vec<u8>)]) -> Vec<u8> {
    frames.iter().flat_map(|f| f.2.iter().copied()).collect()
}

/// The bytes of a complete run dump.
pub fn dump(machine: &Machine, run: u32, score: f64, robots: &[Vec<Step>]) -> Vec<u8> {
    join(&frames(machine, run, score, robots))
}

/// Decodes and adds one dump.
pub fn add(builder: &mut DatasetBuilder, name: &str, bytes: &[u8]) -> Result<(), LoadError> {
    builder.add_bytes(Path::new(name), bytes)
}

pub fn dataset(dumps: Vec<(String, Vec<u8>)>) -> Dataset {
    let mut builder = DatasetBuilder::new();
    for (name, bytes) in dumps {
        add(&mut builder, &name, &bytes).unwrap();
    }
    builder.finish().unwrap()
}

/// The hand-worked episodes of [`TWO_STATES`]: four robots, four steps each.
/// A visits S0 and S1; B stays in S0 seeing black twice; C visits S1 and fires back; D stays in
/// S0 seeing black once.
pub fn hand_episodes(m: &Machine) -> [Vec<Step>; 4] {
    use Ground::*;
    let a = floor(
        m,
        &[(White, None), (Black, Some(0)), (Black, None), (Gray, None)],
    );
    let b = floor(
        m,
        &[(White, None), (Black, None), (White, None), (Black, None)],
    );
    let c = floor(
        m,
        &[
            (White, None),
            (Black, Some(0)),
            (Black, None),
            (White, Some(0)),
        ],
    );
    let d = floor(
        m,
        &[(White, None), (Gray, None), (Black, None), (White, None)],
    );
    [a, b, c, d]
}

/// The hand-worked data set: run 1 (score 4) holds robots A and B of [`hand_episodes`], run 2
/// (score 2) robots C and D.
pub fn hand_dataset() -> Dataset {
    let m = machine(TWO_STATES);
    let [a, b, c, d] = hand_episodes(&m);
    dataset(vec![
        ("run1.bin".into(), dump(&m, 1, 4.0, &[a, b])),
        ("run2.bin".into(), dump(&m, 2, 2.0, &[c, d])),
    ])
}

pub fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
}
