//! Estimating many modified machines from one data set: 200 episodes × 1200 steps of a 4-state
//! foraging machine; every single-state removal and 4 parameter variations, each with every
//! estimator (the paper's, the per-step, the model, DR and WDR). Targets: every estimator
//! together for one target ≤ 5 ms on one core (bootstrap excluded), and the bootstrap of all of
//! them (1,000 resamples of the runs) ≤ 200 ms. Both are also measured on 10 simulated runs of
//! the canonical foraging machine (20 robots, 1200 steps), the case the model was made for.
//!
//! The episodes are sampled from the machine under AutoMoDe's semantics with a synthetic
//! observation process (sticky floor colour, random-walk neighbour count): the estimator's cost
//! depends on how many distinct (state, observation, action) keys the steps have, not on the
//! physics behind them.
//!
//! Run with `cargo bench -p pfsm-host --bench estimate` (`-- --no-bootstrap` for the point
//! estimates alone; `-- --once` times each part once, for instruction counts under
//! `valgrind --tool=cachegrind`, which this VM's drifting speed makes the steadier comparison).

#[path = "../tests/estimate_common/mod.rs"]
mod common;

use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use pfsm_host::episode::DatasetBuilder;
use pfsm_host::estimate::model::{Plan, Resolution};
use pfsm_host::estimate::world::{self, World};
use pfsm_host::estimate::{
    estimate, evaluate, intervals, Evidence, IntervalSettings, Likelihood, ModelResampling,
    Modification, Setting, Target,
};
use pfsm_shared::trace::Step;
use pfsm_shared::{Ground, Machine, Observation};
use rand_core::{RngCore, SeedableRng};
use rand_pcg::Pcg64Mcg;

const RUNS: u32 = 10;
const ROBOTS: usize = 20;
const STEPS: usize = 1200;

fn uniform(rng: &mut Pcg64Mcg) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// One robot's steps sampled from `machine`.
fn sample(machine: &Machine, rng: &mut Pcg64Mcg) -> Vec<Step> {
    let mut ground = Ground::White;
    let mut neighbours: i32 = 3;
    let observe = |rng: &mut Pcg64Mcg| {
        if uniform(rng) < 0.05 {
            ground = match rng.next_u32() % 3 {
                0 => Ground::Black,
                1 => Ground::Gray,
                _ => Ground::White,
            };
        }
        neighbours = (neighbours + (rng.next_u32() % 3) as i32 - 1).clamp(0, 19);
        Observation {
            ground,
            neighbours: neighbours as u8,
        }
    };
    common::follow(machine, STEPS, rng, observe, uniform)
}

/// The dumps of `RUNS` runs; the score counts steps in state 1 on a black floor.
fn dumps(machine: &Machine) -> Vec<Vec<u8>> {
    let mut rng = Pcg64Mcg::seed_from_u64(7);
    (0..RUNS)
        .map(|run| {
            let robots: Vec<Vec<Step>> = (0..ROBOTS).map(|_| sample(machine, &mut rng)).collect();
            let score = robots
                .iter()
                .flatten()
                .filter(|s| s.state == 1 && s.observation.ground == Ground::Black)
                .count() as f64
                / 100.0;
            common::dump(machine, run, score, &robots)
        })
        .collect()
}

fn targets(machine: &Machine) -> Vec<Target> {
    let mut modifications: Vec<Modification> = (0..machine.len() as u8)
        .map(|state| Modification::RemoveState {
            state,
            settings: Vec::new(),
        })
        .collect();
    for set in ["0.0.p=0.3", "0.0.p=0.7", "1.1.p=0.2", "1.1.p=0.7"] {
        modifications.push(Modification::Set(vec![set.parse::<Setting>().unwrap()]));
    }
    modifications
        .iter()
        .map(|m| Target::new(machine, m).unwrap())
        .collect()
}

/// Best of `rounds` timings of `f` (one with `-- --once`, to count instructions under
/// cachegrind rather than time).
fn best(rounds: usize, mut f: impl FnMut()) -> Duration {
    let rounds = if std::env::args().any(|a| a == "--once") {
        rounds.min(1)
    } else {
        rounds
    };
    (0..rounds)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed()
        })
        .min()
        .unwrap_or_default()
}

fn main() {
    let machine = common::machine(common::FOUR_STATES);
    let dumps = dumps(&machine);
    let bytes: usize = dumps.iter().map(Vec::len).sum();
    let load = || {
        let mut builder = DatasetBuilder::new();
        for (i, d) in dumps.iter().enumerate() {
            builder
                .add_bytes(Path::new(&format!("run{i}.bin")), d)
                .unwrap();
        }
        builder.finish().unwrap()
    };
    let data = load();
    assert_eq!(data.episodes.len(), RUNS as usize * ROBOTS);
    let targets = targets(&machine);
    let evidence = Evidence::new(&data);
    let estimate_all = |evidence: &Evidence, likelihood| {
        for t in &targets {
            black_box(estimate(evidence, t, likelihood).ok());
        }
    };

    println!(
        "data: {} episodes × {STEPS} steps, {} dumps, {bytes} bytes; {} targets × 8 estimators",
        data.episodes.len(),
        dumps.len(),
        targets.len()
    );
    let rounds = 30;
    let decode = best(5, || {
        black_box(load());
    });
    let condense = best(rounds, || {
        black_box(Evidence::new(&data));
    });
    for likelihood in [Likelihood::Exact, Likelihood::Analyzer] {
        let per_targets = best(rounds, || estimate_all(&evidence, likelihood));
        println!(
            "{likelihood:>9}: condense {:.3} ms + {} targets {:.3} ms = estimation {:.3} ms \
             ({:.1} µs per target)",
            ms(condense),
            targets.len(),
            ms(per_targets),
            ms(condense + per_targets),
            per_targets.as_secs_f64() * 1e6 / targets.len() as f64
        );
    }
    let together = best(5, || {
        let data = load();
        let evidence = Evidence::new(&data);
        estimate_all(&evidence, Likelihood::Exact);
    });
    println!(
        "decode + load {:.3} ms; decode + load + condense + estimate {:.3} ms",
        ms(decode),
        ms(together)
    );
    per_target("synthetic 4-state", &evidence, &targets);

    // The canonical machine, simulated.
    let canonical = common::machine(
        "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 --s1 2 --n1 1 \
         --n1x0 0 --c1x0 2 --p1x0 0.12",
    );
    let config = sim_hal::RunConfig::new(sim_hal::Mission::foraging());
    let mut builder = DatasetBuilder::new();
    for r in 0..RUNS {
        let outcome = sim_hal::run(&canonical, &config, r, 100 + u64::from(r)).unwrap();
        builder
            .add_bytes(Path::new(&format!("run{r}.bin")), &outcome.dump())
            .unwrap();
    }
    let simulated = builder.finish().unwrap();
    let evidence = Evidence::new(&simulated);
    per_target("simulated canonical", &evidence, &targets_of(&canonical));

    // With the world: each behaviour run alone, once per data set, then the same targets.
    for (name, data, targets) in [
        ("synthetic 4-state", &data, targets.clone()),
        ("simulated canonical", &simulated, targets_of(&canonical)),
    ] {
        let start = Instant::now();
        let world = World::simulate(data, world::SEED).unwrap();
        println!(
            "{name}: the world ({} behaviour states alone, {} runs each) {:.1} ms, once per data set",
            world.alone.len(),
            world::RUNS,
            ms(start.elapsed())
        );
        let mut evidence = Evidence::new(data);
        evidence.world = Some(world);
        per_target(&format!("{name}, with the world"), &evidence, &targets);
    }
}

fn targets_of(machine: &Machine) -> Vec<Target> {
    let mut out = vec![Target::new(
        machine,
        &Modification::RemoveState {
            state: 1,
            settings: Vec::new(),
        },
    )
    .unwrap()];
    for set in ["0.0.p=0.74", "1.0.p=0.3"] {
        out.push(
            Target::new(
                machine,
                &Modification::Set(vec![set.parse::<Setting>().unwrap()]),
            )
            .unwrap(),
        );
    }
    out
}

/// Every estimator for one target, and the bootstrap of all of them, per target.
fn per_target(name: &str, evidence: &Evidence, targets: &[Target]) {
    // The behaviour's own model terms are computed once per data set: warm them.
    black_box(evaluate(evidence, &targets[0], Likelihood::Exact));
    let every = best(10, || {
        for t in targets {
            black_box(evaluate(evidence, t, Likelihood::Exact));
        }
    });
    let settings = IntervalSettings {
        model: ModelResampling::Refit,
        ..IntervalSettings::default()
    };
    let estimations: Vec<_> = targets
        .iter()
        .map(|t| evaluate(evidence, t, Likelihood::Exact))
        .collect();
    // `-- --no-bootstrap` leaves the bootstrap out (to profile the point estimates alone).
    let rounds = if std::env::args().any(|a| a == "--no-bootstrap") {
        0
    } else {
        2
    };
    let boot = best(rounds, || {
        for (t, e) in targets.iter().zip(&estimations) {
            black_box(intervals(evidence, t, e, &settings).ok());
        }
    });
    let linear = IntervalSettings {
        model: ModelResampling::Linear,
        ..settings
    };
    let fast = best(rounds, || {
        for (t, e) in targets.iter().zip(&estimations) {
            black_box(intervals(evidence, t, e, &linear).ok());
        }
    });
    let all: Vec<usize> = (0..evidence.decisions.runs).collect();
    let settled: Vec<String> = targets
        .iter()
        .map(|t| {
            let resolution = Resolution::for_machines(&evidence.behaviour, &t.machine);
            let model = evidence.observations.fit(&all, resolution);
            match Plan::new(t, &model, &evidence.observations.executed) {
                Ok(plan) => model
                    .values(&plan, evidence.decisions.horizon, true)
                    .settled_after()
                    .to_string(),
                Err(_) => "–".to_owned(),
            }
        })
        .collect();
    println!(
        "{name}: the model's backward induction settles after {} of {} steps",
        settled.join(", "),
        evidence.decisions.horizon
    );
    println!(
        "{name}: every estimator {:.3} ms per target (one core); bootstrap of them all, {} \
         resamples, {:.1} ms per target refitting the model, {:.1} ms linearised ({} threads)",
        ms(every) / targets.len() as f64,
        settings.resamples,
        ms(boot) / targets.len() as f64,
        ms(fast) / targets.len() as f64,
        rayon::current_num_threads()
    );
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}
