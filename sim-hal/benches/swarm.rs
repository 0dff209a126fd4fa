//! Robot-steps per second and real-time factor of a whole run (20 robots, 120 s) with the
//! firmware's controller in the loop through the simulated HAL, on one core: foraging, then the
//! same machines on aggregation and grid exploration, side by side.
//!
//! `cargo bench -p sim-hal --bench swarm` (`SWARM_BENCH_MISSION=aggregation` with
//! `SWARM_BENCH_COUNT` counts that mission's runs instead of foraging's).

use std::hint::black_box;
use std::time::Instant;

use pfsm_shared::parse;
use pfsm_shared::trace::MissionKind;
use sim_hal::{record, replay, run, run_score, Mission, Mode, RunConfig};

const CANONICAL: &str = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12";
/// A four-state machine from the AutoMoDe foraging results (attraction, neighbour conditions).
const BUSY: &str = "--nstates 4 --s0 0 --rwm0 4 --n0 2 --n0x0 0 --c0x0 0 --p0x0 0.5 --n0x1 0 --c0x1 3 --p0x1 6 --w0x1 15.42 --s1 2 --n1 2 --n1x0 0 --c1x0 2 --p1x0 0.13 --n1x1 0 --c1x1 2 --p1x1 0.45 --s2 4 --att2 4.89 --n2 2 --n2x0 0 --c2x0 2 --p2x0 0.16 --n2x1 0 --c2x1 5 --p2x1 0.44 --s3 1 --n3 3 --n3x0 2 --c3x0 5 --p3x0 0.44 --n3x1 1 --c3x1 4 --p3x1 8 --w3x1 1.65 --n3x2 0 --c3x2 4 --p3x2 6 --w3x2 9.63";

/// Best of several batches, so that other load on the machine shows as little as possible.
fn measure(label: &str, machine: &str, mode: Mode) {
    measure_on(MissionKind::Foraging, label, machine, mode);
}

fn measure_on(kind: MissionKind, label: &str, machine: &str, mode: Mode) {
    let m = parse(machine).expect("valid machine");
    let config = RunConfig {
        mode,
        ..RunConfig::new(Mission::of(kind))
    };
    for seed in 0..3 {
        black_box(run(&m, &config, 0, seed).expect("run"));
    }
    let runs = 20u64;
    let mut best = f64::INFINITY;
    for batch in 0..7 {
        let start = Instant::now();
        for seed in 0..runs {
            black_box(run(&m, &config, 0, batch * runs + seed).expect("run"));
        }
        best = best.min(start.elapsed().as_secs_f64());
    }
    let mission = Mission::of(kind);
    let per_run = best / runs as f64;
    let robot_steps = (mission.robots as u64 * mission.steps as u64) as f64;
    let simulated = mission.steps as f64 / 10.0;
    println!(
        "{label}: {:.2} M robot-steps/s, {:.3} ms per 20-robot 120 s run, real-time factor {:.0}",
        robot_steps / per_run / 1e6,
        per_run * 1e3,
        simulated / per_run
    );
}

/// The firmware's share: the controllers and their simulated devices replaying recorded
/// readings, without the world (the same traces as the closed-loop runs).
fn measure_firmware_alone(label: &str, machine: &str) {
    let m = parse(machine).expect("valid machine");
    let config = RunConfig::new(Mission::foraging());
    let runs = 20u64;
    let recordings: Vec<_> = (0..runs)
        .map(|seed| record(&m, &config, 0, seed).expect("run").1)
        .collect();
    for (seed, recording) in recordings.iter().enumerate().take(3) {
        black_box(replay(&m, &config, 0, seed as u64, recording).expect("replay"));
    }
    let mut best = f64::INFINITY;
    for _ in 0..7 {
        let start = Instant::now();
        for (seed, recording) in recordings.iter().enumerate() {
            black_box(replay(&m, &config, 0, seed as u64, recording).expect("replay"));
        }
        best = best.min(start.elapsed().as_secs_f64());
    }
    let mission = Mission::foraging();
    let per_run = best / runs as f64;
    let robot_steps = (mission.robots as u64 * mission.steps as u64) as f64;
    println!(
        "{label}: {:.2} M robot-steps/s, {:.3} ms per 20-robot 120 s run",
        robot_steps / per_run / 1e6,
        per_run * 1e3,
    );
}

/// `SWARM_BENCH_COUNT=N`: only N firmware-in-the-loop runs of the canonical machine, for
/// instruction counts under `valgrind --tool=callgrind` (wall time is meaningless on a loaded host).
/// With `SWARM_BENCH_REPLAY=1` as well, the runs are recorded first and only their replays
/// counted (subtract a run of `SWARM_BENCH_COUNT=0`, which only records).
/// `SWARM_BENCH_MACHINES=FILE` replaces the canonical machine by the AutoMoDe strings of FILE
/// (one per line, `#` comments), each run N times: a design's mix of machines, such as
/// `benches/design-mix.txt` (`SWARM_BENCH_MODE=direct` without the firmware's drivers,
/// `SWARM_BENCH_SCORE=1` scores alone as a design without dumps runs them).
fn count_only(runs: u64) {
    if let Ok(file) = std::env::var("SWARM_BENCH_MACHINES") {
        let text = std::fs::read_to_string(&file).expect("a readable machine list");
        let score_only = std::env::var_os("SWARM_BENCH_SCORE").is_some();
        let mode = match std::env::var("SWARM_BENCH_MODE").as_deref() {
            Ok("direct") => Mode::Direct,
            _ => Mode::Firmware,
        };
        let config = RunConfig {
            mode,
            ..RunConfig::new(Mission::foraging())
        };
        let machines = text.lines().map(str::trim);
        for line in machines.filter(|l| !l.is_empty() && !l.starts_with('#')) {
            let m = parse(line).expect("valid machine");
            for seed in 0..runs {
                if score_only {
                    black_box(run_score(&m, &config, 0, seed).expect("run"));
                } else {
                    black_box(run(&m, &config, 0, seed).expect("run"));
                }
            }
        }
        return;
    }
    let m = parse(CANONICAL).expect("valid machine");
    let kind = std::env::var("SWARM_BENCH_MISSION")
        .ok()
        .map(|name| MissionKind::from_name(&name).expect("a mission name"))
        .unwrap_or_default();
    let config = RunConfig::new(Mission::of(kind));
    if std::env::var_os("SWARM_BENCH_REPLAY").is_some() {
        let recordings: Vec<_> = (0..runs.max(1))
            .map(|seed| record(&m, &config, 0, seed).expect("run").1)
            .collect();
        for (seed, recording) in recordings.iter().enumerate().take(runs as usize) {
            black_box(replay(&m, &config, 0, seed as u64, recording).expect("replay"));
        }
        return;
    }
    for seed in 0..runs {
        black_box(run(&m, &config, 0, seed).expect("run"));
    }
}

fn main() {
    if let Some(n) = std::env::var("SWARM_BENCH_COUNT")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        count_only(n);
        return;
    }
    measure(
        "firmware in the loop, canonical machine",
        CANONICAL,
        Mode::Firmware,
    );
    measure(
        "firmware in the loop, 4-state machine  ",
        BUSY,
        Mode::Firmware,
    );
    measure(
        "direct, canonical machine               ",
        CANONICAL,
        Mode::Direct,
    );
    measure_firmware_alone("firmware and devices alone, canonical   ", CANONICAL);
    for kind in MissionKind::ALL {
        for (name, machine) in [("canonical", CANONICAL), ("4-state  ", BUSY)] {
            let label = format!("{:<16} firmware in the loop, {name}", kind.name());
            measure_on(kind, &label, machine, Mode::Firmware);
        }
    }
}
