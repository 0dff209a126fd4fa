//! One race on synthetic scores: clearly worse candidates go, clearly better ones stay, elites
//! are protected until their earlier instances are replayed, and the budget is never exceeded.

use std::convert::Infallible;

use pfsm_host::design::race::{race, RaceSettings, RaceStop, Ranking};

/// A deterministic noise in [−1, 1) from a task and a candidate (SplitMix64 finaliser).
fn noise(task: usize, candidate: usize) -> f64 {
    let mut z = (task as u64) << 32 ^ candidate as u64 ^ 0x9e37_79b9_7f4a_7c15;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

fn settings(min_survival: usize, max_experiments: u64) -> RaceSettings {
    RaceSettings {
        first_test: 5,
        each_test: 1,
        confidence: 0.95,
        min_survival,
        elitist_limit: 2,
        max_experiments,
        ranking: Ranking::Irace,
    }
}

/// Means of the synthetic candidates: 0 is clearly better, 5 clearly worse, the rest alike.
const MEANS: [f64; 6] = [10.0, 0.0, 0.0, 0.0, 0.0, -10.0];

fn score(task: usize, c: usize) -> f64 {
    MEANS[c] + noise(task, c)
}

#[test]
fn drops_the_clearly_worse_and_keeps_the_clearly_better() {
    let mut calls = Vec::new();
    let out = race(
        &settings(1, 10_000),
        6,
        Vec::new(),
        Some(40),
        |task, which| {
            calls.push((task, which.to_vec()));
            Ok::<_, Infallible>(which.iter().map(|&c| score(task, c)).collect())
        },
    )
    .unwrap();
    assert!(!out.alive[5], "the clearly worse candidate survived");
    assert!(out.alive[0], "the clearly better candidate was dropped");
    assert_eq!(out.ranking[0], 0);
    // Nobody is tested before the fifth instance: the first five tasks ran every candidate.
    for (task, which) in &calls[..5] {
        assert_eq!(which, &[0, 1, 2, 3, 4, 5], "task {task}");
    }
    // The worse one was dropped at the first test, so it never ran again.
    assert!(calls[5..].iter().all(|(_, w)| !w.contains(&5)));
    let evaluated: usize = calls.iter().map(|(_, w)| w.len()).sum();
    assert_eq!(out.evaluations, evaluated as u64);
}

#[test]
fn equal_candidates_survive_and_the_race_ends_when_instances_run_out() {
    // Same mean, independent noise: the test should rarely reject, and never the whole field.
    let out = race(
        &settings(1, 10_000),
        5,
        Vec::new(),
        Some(12),
        |task, which| Ok::<_, Infallible>(which.iter().map(|&c| noise(task, c)).collect()),
    )
    .unwrap();
    assert!(out.alive.iter().filter(|&&a| a).count() >= 2);
    assert_eq!(out.stop, RaceStop::InstancesExhausted);
    assert_eq!(out.scores.len(), 12);
}

#[test]
fn the_budget_is_never_exceeded() {
    for budget in [6, 23, 30, 31, 47, 100] {
        let mut spent = 0u64;
        let out = race(&settings(2, budget), 6, Vec::new(), None, |task, which| {
            spent += which.len() as u64;
            Ok::<_, Infallible>(which.iter().map(|&c| noise(task, c)).collect())
        })
        .unwrap();
        assert!(spent <= budget, "spent {spent} of {budget}");
        assert_eq!(out.evaluations, spent);
        if out.stop == RaceStop::Budget {
            assert!(spent + out.alive.iter().filter(|&&a| a).count() as u64 > budget);
        }
    }
}

#[test]
fn elites_are_replayed_not_rerun_and_protected_until_then() {
    // Candidates 0 and 1 are elites with results on 8 earlier instances; the race starts with
    // one new instance (task 0), then replays the 8 earlier ones (tasks 1..=8).
    // Elite 1 is clearly the worst, but must survive until its earlier instances are replayed.
    let means = [1.0, -10.0, 0.0, 0.0, 0.0, 0.0];
    let f = |task: usize, c: usize| means[c] + noise(task, c);
    let mut prior = vec![vec![None; 6]];
    for task in 1..=8 {
        prior.push(vec![
            Some(f(task, 0)),
            Some(f(task, 1)),
            None,
            None,
            None,
            None,
        ]);
    }
    let mut calls: Vec<(usize, Vec<usize>)> = Vec::new();
    // With N_min = 2 the race would stop as soon as only the two elites were left (irace's rule),
    // so take N_min = 1 to see the worse elite eliminated once its protection ends.
    let out = race(
        &settings(1, 10_000),
        6,
        prior.clone(),
        Some(30),
        |task, which| {
            calls.push((task, which.to_vec()));
            Ok::<_, Infallible>(which.iter().map(|&c| f(task, c)).collect())
        },
    )
    .unwrap();
    // The new instance runs everyone; the replayed ones only the new candidates.
    assert_eq!(calls[0], (0, vec![0, 1, 2, 3, 4, 5]));
    for (task, which) in calls.iter().filter(|(t, _)| (1..=8).contains(t)) {
        assert!(!which.contains(&0) && !which.contains(&1), "task {task}");
    }
    assert!(
        !out.alive[1],
        "the clearly worse elite survived the whole race"
    );
    assert!(out.alive[0]);
    // Elites' known results are kept, not overwritten.
    assert_eq!(out.scores[3][1], Some(f(3, 1)));

    // Cut after 6 instances, before its earlier instances are all replayed, the worse elite is
    // still protected, although the tests at tasks 5 and 6 would have dropped it.
    let out = race(&settings(2, 10_000), 6, prior, Some(6), |task, which| {
        Ok::<_, Infallible>(which.iter().map(|&c| f(task, c)).collect())
    })
    .unwrap();
    assert!(out.alive[1], "a protected elite was dropped");
    assert_eq!(out.stop, RaceStop::InstancesExhausted);
}

#[test]
fn shared_ranking_compares_new_candidates_with_elites_on_equal_terms() {
    // Two elites with results on 6 earlier instances, both poor; six new candidates, one of
    // them (candidate 2) clearly the best. With N_min = 8 the race stops as soon as every earlier
    // instance has a result from some alive candidate, before the new candidates have replayed
    // them all: irace then ranks the elites (more instances) first whatever their results.
    let means = [0.0, 0.5, 10.0, 1.0, 1.0, 1.0, 1.0, 1.0];
    let f = |task: usize, c: usize| means[c] + noise(task, c);
    let mut prior = vec![vec![None; 8]];
    for task in 1..=6 {
        let mut row = vec![None; 8];
        row[0] = Some(f(task, 0));
        row[1] = Some(f(task, 1));
        prior.push(row);
    }
    let run = |ranking: Ranking| {
        let s = RaceSettings {
            ranking,
            ..settings(8, 10_000)
        };
        race(&s, 8, prior.clone(), Some(30), |task, which| {
            Ok::<_, Infallible>(which.iter().map(|&c| f(task, c)).collect())
        })
        .unwrap()
    };
    let irace = run(Ranking::Irace);
    assert_eq!(irace.stop, RaceStop::MinSurvivors);
    assert_eq!(&irace.ranking[..2], &[1, 0], "irace: elites first");
    let shared = run(Ranking::Shared);
    assert_eq!(shared.scores, irace.scores, "only the order differs");
    assert_eq!(shared.ranking[0], 2, "shared: the best new candidate first");
    let mut a = irace.ranking.clone();
    let mut b = shared.ranking.clone();
    a.sort_unstable();
    b.sort_unstable();
    assert_eq!(a, b, "the same survivors");
}
