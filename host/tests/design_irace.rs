//! Iterated racing on synthetic objectives: exact budget accounting, reproducibility across job
//! counts, improvement over iterations, and typed errors.

use std::convert::Infallible;
use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use pfsm_host::design::race::Ranking;
use pfsm_host::design::{
    design, DesignError, DesignSettings, Evaluator, Instances, Progress, Space, SpaceConfig,
};
use pfsm_shared::{Behaviour, Machine};

/// SplitMix64: a well-mixed 64-bit hash.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A number in [−1, 1) from a hash.
fn unit(h: u64) -> f64 {
    (h >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// FNV-1a of the machine's AutoMoDe string.
fn machine_hash(m: &Machine) -> u64 {
    m.to_string().bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ b as u64).wrapping_mul(0x100_0000_01b3)
    })
}

/// The structure the synthetic objective rewards: three states, phototaxis everywhere, and an
/// exploration `rwm` near 50 if there is one.
fn objective(m: &Machine) -> f64 {
    let n = m.len() as f64;
    let photo = m
        .states()
        .iter()
        .filter(|s| matches!(s.behaviour, Behaviour::Phototaxis))
        .count() as f64;
    let rwm: f64 = m
        .states()
        .iter()
        .map(|s| match s.behaviour {
            Behaviour::Exploration { rwm } => 0.5 - (rwm - 50.0).abs() / 100.0,
            _ => 0.0,
        })
        .sum();
    -(n - 3.0).abs() + 2.0 * photo / n + rwm / n
}

/// Objective plus noise: a part shared by every machine on a seed (the instance's difficulty)
/// and a part of its own.
struct Synthetic {
    calls: AtomicU64,
    seen: Mutex<Vec<u64>>,
}

impl Synthetic {
    fn new() -> Self {
        Synthetic {
            calls: AtomicU64::new(0),
            seen: Mutex::new(Vec::new()),
        }
    }
}

impl Evaluator for Synthetic {
    type Error = Infallible;

    fn evaluate(&self, m: &Machine, instance: u64, evaluation: u64) -> Result<f64, Infallible> {
        self.calls.fetch_add(1, Ordering::Relaxed);
        self.seen.lock().unwrap().push(evaluation);
        let shared = unit(mix(instance));
        let own = unit(mix(instance ^ machine_hash(m)));
        Ok(objective(m) + 0.5 * shared + 0.3 * own)
    }
}

fn space() -> Space {
    Space::new(SpaceConfig::CHOCOLATE_6S).unwrap()
}

#[test]
fn budget_accounting_is_exact() {
    for budget in [1_350, 2_000, 3_001] {
        let evaluator = Synthetic::new();
        let settings = DesignSettings::new(budget, 7);
        let mut reported = 0;
        let result = design(&space(), &evaluator, &settings, |p| {
            if let Progress::Evaluated {
                evaluations_used, ..
            } = p
            {
                reported = evaluations_used;
            }
        })
        .unwrap();
        let calls = evaluator.calls.load(Ordering::Relaxed);
        assert_eq!(calls, result.evaluations_used);
        assert!(result.evaluations_used <= budget);
        assert_eq!(reported, result.evaluations_used);
        assert_eq!(result.evaluations.len() as u64, result.evaluations_used);
        let spent: u64 = result.iterations.iter().map(|i| i.evaluations).sum();
        assert_eq!(spent, result.evaluations_used);
        // Evaluation indices are 0, 1, 2, ... with no gap or repeat.
        let mut seen = evaluator.seen.into_inner().unwrap();
        seen.sort_unstable();
        assert!(seen.iter().copied().eq(0..calls));
        for (k, r) in result.evaluations.iter().enumerate() {
            assert_eq!(r.evaluation, k as u64);
        }
        // Per-iteration budgets are respected.
        for it in &result.iterations {
            assert!(it.evaluations <= it.budget, "iteration {}", it.iteration);
        }
        // Most of the budget is used (irace stops only when no useful race fits).
        assert!(
            result.evaluations_used * 10 >= budget * 8,
            "{result:?}",
            result = result.stop
        );
    }
}

#[test]
fn same_seed_same_design_for_any_number_of_jobs() {
    let mut settings = DesignSettings::new(2_500, 11);
    let serial = design(&space(), &Synthetic::new(), &settings, |_| {}).unwrap();
    for jobs in [2, 3, 8] {
        settings.jobs = jobs;
        let parallel = design(&space(), &Synthetic::new(), &settings, |_| {}).unwrap();
        assert_eq!(serial, parallel, "{jobs} jobs");
    }
    settings.seed = 12;
    let other = design(&space(), &Synthetic::new(), &settings, |_| {}).unwrap();
    assert_ne!(serial.candidates, other.candidates);
    // The shared-instances ranking (not irace's) is as reproducible.
    settings.ranking = Ranking::Shared;
    settings.jobs = 1;
    let serial = design(&space(), &Synthetic::new(), &settings, |_| {}).unwrap();
    settings.jobs = 3;
    let parallel = design(&space(), &Synthetic::new(), &settings, |_| {}).unwrap();
    assert_eq!(serial, parallel, "shared ranking, 3 jobs");
    assert_ne!(serial, other, "the ranking changes the design");
}

#[test]
fn mutants_are_reproducible_and_stay_near_their_parents() {
    let space = space();
    let mut settings = DesignSettings::new(2_500, 11);
    let irace = design(&space, &Synthetic::new(), &settings, |_| {}).unwrap();
    settings.mutation = Some(0.1);
    let serial = design(&space, &Synthetic::new(), &settings, |_| {}).unwrap();
    settings.jobs = 3;
    let parallel = design(&space, &Synthetic::new(), &settings, |_| {}).unwrap();
    assert_eq!(serial, parallel, "mutants, 3 jobs");
    // The first race is irace's in both (uniform samples); later candidates differ.
    let first = |r: &pfsm_host::design::DesignResult| -> Vec<String> {
        r.candidates
            .iter()
            .filter(|c| c.iteration == 1)
            .map(|c| c.machine.to_string())
            .collect()
    };
    assert_eq!(first(&serial), first(&irace));
    assert_ne!(serial.candidates, irace.candidates);
    // A mutant differs from its parent in a few values; irace's children in most of them.
    let changed = |r: &pfsm_host::design::DesignResult| -> f64 {
        let (mut differ, mut shared) = (0usize, 0usize);
        for c in r.candidates.iter().filter(|c| c.iteration > 1) {
            let parent = &r.candidates[c.parent.unwrap()].configuration;
            for (a, b) in c.configuration.values().iter().zip(parent.values()) {
                if let (Some(a), Some(b)) = (a, b) {
                    shared += 1;
                    differ += usize::from(a != b);
                }
            }
        }
        differ as f64 / shared as f64
    };
    let (mutants, children) = (changed(&serial), changed(&irace));
    assert!(
        mutants < 0.2,
        "mutants changed {mutants} of their parents' values"
    );
    assert!(children > 0.4, "irace's children changed {children}");
    // No mutant is a copy of its parent (a machine this large always has another neighbour).
    for (i, c) in serial.candidates.iter().enumerate() {
        if let Some(parent) = c.parent {
            let parent = &serial.candidates[parent].configuration;
            assert_ne!(&c.configuration, parent, "candidate {i}");
        }
    }
    // A rate outside (0, 1] is refused.
    settings.mutation = Some(0.0);
    assert!(design(&space, &Synthetic::new(), &settings, |_| {}).is_err());
}

#[test]
fn the_design_improves_over_iterations() {
    for seed in [1, 2, 3] {
        let settings = DesignSettings::new(5_000, seed);
        let result = design(&space(), &Synthetic::new(), &settings, |_| {}).unwrap();
        assert!(
            result.iterations.len() >= 4,
            "seed {seed}: {} iterations",
            result.iterations.len()
        );
        let first = &result.iterations[0];
        let sampled_first: Vec<f64> = result
            .candidates
            .iter()
            .filter(|c| c.iteration == 1)
            .map(|c| objective(&c.machine))
            .collect();
        let mean_first = sampled_first.iter().sum::<f64>() / sampled_first.len() as f64;
        let best_first = objective(&result.candidates[first.elites[0]].machine);
        let best_last = objective(&result.elites[0].machine);
        assert!(
            best_last > mean_first + 1.5,
            "seed {seed}: final elite {best_last}, first sample mean {mean_first}"
        );
        assert!(
            best_last >= best_first,
            "seed {seed}: final elite {best_last}, first elite {best_first}"
        );
        // Later iterations sample around the elites: their candidates are better on average.
        // The last iterations together (at least 10 candidates): the very last one may sample a
        // single candidate, too few to say anything.
        let mut from = result.iterations.last().unwrap().iteration;
        let count = |from: usize| {
            result
                .candidates
                .iter()
                .filter(|c| c.iteration >= from)
                .count()
        };
        while from > 2 && count(from) < 10 {
            from -= 1;
        }
        let sampled_last: Vec<f64> = result
            .candidates
            .iter()
            .filter(|c| c.iteration >= from)
            .map(|c| objective(&c.machine))
            .collect();
        let mean_last = sampled_last.iter().sum::<f64>() / sampled_last.len().max(1) as f64;
        assert!(
            mean_last > mean_first + 1.0,
            "seed {seed}: last sample mean {mean_last}, first {mean_first}"
        );
        // The trace of every elite can be found by candidate index.
        let e = &result.elites[0];
        assert_eq!(result.runs_of(e.candidate).count(), e.evaluations);
    }
}

/// A three-state machine that scores well in [`Synthetic`].
const GOOD: &str = "--nstates 3 --s0 2 --n0 1 --n0x0 0 --c0x0 5 --p0x0 0.5 \
                    --s1 2 --n1 1 --n1x0 1 --c1x0 5 --p1x0 0.5 \
                    --s2 2 --n2 1 --n2x0 0 --c2x0 5 --p2x0 0.5";

#[test]
fn initial_machines_are_raced_first() {
    let good: Machine = GOOD.parse().unwrap();
    let mut settings = DesignSettings::new(2_000, 5);
    settings.initial = vec![good.clone()];
    let result = design(&space(), &Synthetic::new(), &settings, |_| {}).unwrap();
    assert_eq!(result.candidates[0].machine, good);
    assert_eq!(result.candidates[0].parent, None);
}

/// Scores like [`Synthetic`], plus 5 for `best` on its first run on an instance and 15 on the
/// next ones: of two copies of `best` raced side by side, both far ahead of every other machine,
/// the younger (run second) wins every instance.
struct SecondCopyWins {
    best: Machine,
    runs: Mutex<std::collections::HashMap<u64, u32>>,
}

impl Evaluator for SecondCopyWins {
    type Error = Infallible;

    fn evaluate(&self, m: &Machine, instance: u64, evaluation: u64) -> Result<f64, Infallible> {
        let bonus = if *m == self.best {
            let mut runs = self.runs.lock().unwrap();
            let seen = runs.entry(instance).or_insert(0);
            *seen += 1;
            if *seen > 1 {
                15.0
            } else {
                5.0
            }
        } else {
            0.0
        };
        Ok(Synthetic::new().evaluate(m, instance, evaluation)? + bonus)
    }
}

#[test]
fn of_identical_survivors_the_oldest_is_the_elite() {
    // irace's extractElites drops duplicates after ordering by id: the older copy stays, at its
    // own rank, though the younger ranked first.
    let good: Machine = GOOD.parse().unwrap();
    let mut settings = DesignSettings::new(2_000, 5);
    settings.initial = vec![good.clone(), good.clone()];
    let evaluator = SecondCopyWins {
        best: good,
        runs: Mutex::default(),
    };
    let result = design(&space(), &evaluator, &settings, |_| {}).unwrap();
    let first = &result.iterations[0];
    let first_race = |c: usize| -> Vec<f64> {
        result
            .runs_of(c)
            .filter(|r| r.iteration == 1)
            .map(|r| r.score)
            .collect()
    };
    let (copy_0, copy_1) = (first_race(0), first_race(1));
    assert_eq!(copy_0.len(), copy_1.len());
    assert!(
        copy_0.iter().zip(&copy_1).all(|(a, b)| b > a),
        "the younger copy wins every instance: {copy_1:?} against {copy_0:?}"
    );
    assert!(first.elites.contains(&0), "{:?}", first.elites);
    assert!(!first.elites.contains(&1), "{:?}", first.elites);
}

#[test]
fn a_finite_instance_list_is_respected() {
    let mut settings = DesignSettings::new(2_000, 5);
    let list: Vec<u64> = (100..120).collect();
    settings.instances = Instances::List(list.clone());
    let result = design(&space(), &Synthetic::new(), &settings, |_| {}).unwrap();
    assert!(result
        .evaluations
        .iter()
        .all(|r| list.contains(&r.instance)));
    assert!(result
        .evaluations
        .iter()
        .all(|r| list[r.instance_index] == r.instance));
}

#[derive(Debug)]
struct Broken;

impl fmt::Display for Broken {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "the simulator crashed")
    }
}

impl std::error::Error for Broken {}

/// Fails on its 100th run; scores NaN for 6-state machines when `nan` is set.
struct Failing {
    nan: bool,
}

impl Evaluator for Failing {
    type Error = Broken;

    fn evaluate(&self, m: &Machine, _instance: u64, evaluation: u64) -> Result<f64, Broken> {
        if self.nan {
            return Ok(if m.len() == 6 { f64::NAN } else { 1.0 });
        }
        if evaluation == 99 {
            Err(Broken)
        } else {
            Ok(m.len() as f64)
        }
    }
}

#[test]
fn errors_are_typed() {
    let settings = DesignSettings::new(2_000, 5);
    match design(&space(), &Failing { nan: false }, &settings, |_| {}) {
        Err(DesignError::Evaluation {
            evaluation: 99,
            source: Broken,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    match design(&space(), &Failing { nan: true }, &settings, |_| {}) {
        Err(DesignError::NonFiniteScore { score, .. }) => assert!(score.is_nan()),
        other => panic!("{other:?}"),
    }
    match design(
        &space(),
        &Synthetic::new(),
        &DesignSettings::new(1_000, 5),
        |_| {},
    ) {
        Err(DesignError::InsufficientBudget {
            budget: 1_000,
            minimum: 1_350,
        }) => {}
        other => panic!("{other:?}"),
    }
    let mut bad = DesignSettings::new(2_000, 5);
    bad.confidence = 1.5;
    let err = design(&space(), &Synthetic::new(), &bad, |_| {}).unwrap_err();
    assert_eq!(
        err.to_string(),
        "setting `confidence` must be strictly between 0 and 1"
    );
    let mut too_big = DesignSettings::new(2_000, 5);
    too_big.initial = vec!["--nstates 5 --s0 1 --n0 1 --n0x0 0 --c0x0 5 --p0x0 0.5 \
                            --s1 1 --n1 1 --n1x0 0 --c1x0 5 --p1x0 0.5 \
                            --s2 1 --n2 1 --n2x0 0 --c2x0 5 --p2x0 0.5 \
                            --s3 1 --n3 1 --n3x0 0 --c3x0 5 --p3x0 0.5 \
                            --s4 1 --n4 1 --n4x0 0 --c4x0 5 --p4x0 0.5"
        .parse()
        .unwrap()];
    let chocolate3 = Space::new(SpaceConfig {
        max_states: 3,
        ..SpaceConfig::CHOCOLATE
    })
    .unwrap();
    match design(&chocolate3, &Synthetic::new(), &too_big, |_| {}) {
        Err(DesignError::InitialMachine { index: 0, .. }) => {}
        other => panic!("{other:?}"),
    }
}

#[test]
fn unusual_spaces_and_settings_complete_within_budget() {
    let one_state = Space::new(SpaceConfig {
        max_states: 1,
        ..SpaceConfig::CHOCOLATE_6S
    })
    .unwrap();
    assert_eq!(one_state.len(), 5);
    let two_states = Space::new(SpaceConfig {
        max_states: 2,
        max_transitions: 1,
        digits: 2,
    })
    .unwrap();
    let cases: Vec<(Space, DesignSettings)> = vec![
        (one_state.clone(), DesignSettings::new(400, 1)),
        (two_states.clone(), DesignSettings::new(900, 2)),
        (space(), {
            // A single seed: every later race only replays it.
            let mut s = DesignSettings::new(1_500, 3);
            s.instances = Instances::List(vec![42]);
            s
        }),
        (two_states, {
            // N_min = 1: races go down to two candidates and the Wilcoxon test.
            let mut s = DesignSettings::new(900, 4);
            s.min_survival = Some(1);
            s.elitist_limit = 0;
            s.soft_restart = false;
            s.sample_instances = false;
            s
        }),
        (space(), {
            let mut s = DesignSettings::new(1_400, 5);
            s.iterations = Some(3);
            s.each_test = 2;
            s.first_test = 4;
            s.jobs = 3;
            s
        }),
    ];
    for (space, settings) in cases {
        let evaluator = Synthetic::new();
        let result = design(&space, &evaluator, &settings, |_| {})
            .unwrap_or_else(|e| panic!("{settings:?}: {e}"));
        assert_eq!(
            evaluator.calls.load(Ordering::Relaxed),
            result.evaluations_used
        );
        assert!(result.evaluations_used <= settings.budget);
        assert!(!result.elites.is_empty());
        for c in &result.candidates {
            assert!(c.machine.len() <= space.config().max_states);
        }
    }
}
