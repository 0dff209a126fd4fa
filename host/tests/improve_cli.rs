//! `pfsm improve` end to end on small swarms: an improving change found and accepted, the same
//! result for any number of jobs (with the screening's options too), and bad input refused
//! before anything is simulated.

#[path = "cli_common/mod.rs"]
mod cli_common;
use cli_common::pfsm;

use std::path::PathBuf;

use pfsm_host::improve::{improve, Change, Screen, Settings};
use pfsm_shared::parse;
use sim_hal::{Mission, RunConfig};

const CANONICAL: &str = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 \
                         --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12";

/// The canonical machine with a harmful third state: exploring robots often stop (fixed
/// probability 0.2 per step) and stay stopped for 50 steps on average.
const HARMFUL: &str = "--nstates 3 --s0 0 --rwm0 5 --n0 2 --n0x0 0 --c0x0 0 --p0x0 0.54 \
                       --n0x1 1 --c0x1 5 --p0x1 0.2 --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12 \
                       --s2 1 --n2 1 --n2x0 0 --c2x0 5 --p2x0 0.02";

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pfsm-improve-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn small(budget: u64, seed: u64, robots: usize, steps: u32) -> Settings {
    let mission = Mission {
        robots,
        steps,
        ..Mission::foraging()
    };
    let mut s = Settings::new(budget, seed, RunConfig::new(mission));
    s.runs = 6;
    s.k = 3;
    s.interval = None;
    s
}

#[test]
fn a_harmful_state_is_found_and_its_removal_accepted() {
    let start = parse(HARMFUL).unwrap();
    let mut s = small(24, 3, 10, 900);
    s.interval = Some(pfsm_host::estimate::IntervalSettings {
        resamples: 50,
        level: 0.95,
        seed: 1,
        ..Default::default()
    });
    let o = improve(&start, None, &s, None, &|_| {}).unwrap();
    assert!(o.simulations <= 24);
    // Among its three best-ranked changes, the estimate has one that undoes the stops (the
    // state, the transition into it, or a lower probability of entering it); the loop accepts it.
    let ranking: Vec<String> = o
        .neighbours
        .iter()
        .filter(|n| n.iteration == 0 && n.rank.is_some())
        .map(|n| format!("{} {:?} {:?} {:?}", n.change, n.rank, n.gain, n.mean))
        .collect();
    let first = o
        .neighbours
        .iter()
        .find(|n| n.iteration == 0 && n.accepted)
        .unwrap_or_else(|| panic!("nothing accepted: {ranking:#?}"));
    let about_stop = match first.change {
        Change::RemoveState { state } => state == 2,
        Change::RemoveTransition { state, transition } => (state, transition) == (0, 1),
        Change::MoveParameter {
            state,
            transition,
            from,
            to,
        } => (state, transition) == (0, 1) && to < from,
        Change::ConditionType { .. } => false,
    };
    assert!(about_stop, "accepted: {}; {ranking:#?}", first.change);
    assert!(first.gain.unwrap() > 0.0);
    assert!(
        first.interval.is_some(),
        "the simulated candidate has an interval"
    );
    assert!(o.history.len() >= 2, "nothing accepted: {:?}", o.history);
    let (before, after) = (&o.history[0], &o.history[1]);
    assert!(
        after.mean > before.mean,
        "{} -> {}",
        before.mean,
        after.mean
    );
    assert!(after.p_value.unwrap() < 0.05);
}

#[test]
fn same_seed_same_result_for_any_number_of_jobs() {
    let start = parse(HARMFUL).unwrap();
    let mut outcomes = Vec::new();
    for jobs in [1, 2] {
        for screen in [Screen::Ope, Screen::Random] {
            let mut s = small(18, 11, 4, 200);
            s.jobs = jobs;
            s.screen = screen;
            outcomes.push(improve(&start, None, &s, None, &|_| {}).unwrap());
        }
    }
    for (a, b) in outcomes[..2].iter().zip(&outcomes[2..]) {
        assert_eq!(a.history, b.history);
        assert_eq!(a.neighbours, b.neighbours);
        assert_eq!(a.simulated, b.simulated);
    }
    // A smaller budget is the start of the same loop.
    let mut s = small(12, 11, 4, 200);
    s.jobs = 2;
    let shorter = improve(&start, None, &s, None, &|_| {}).unwrap();
    assert_eq!(
        shorter.simulated[..],
        outcomes[0].simulated[..shorter.simulated.len()]
    );
}

#[test]
fn past_the_promising_neighbours_more_runs_for_the_first_candidate_and_the_accepted() {
    let start = parse(HARMFUL).unwrap();
    let run = |jobs: usize, budget: u64| {
        let mut s = small(budget, 5, 4, 200);
        s.k = 6;
        s.top_runs = Some(9);
        s.beyond_promising = true;
        s.reference_runs = 4;
        s.jobs = jobs;
        improve(&start, None, &s, None, &|_| {}).unwrap()
    };
    let (a, b) = (run(1, 60), run(2, 60));
    assert_eq!(a.history, b.history);
    assert_eq!(a.neighbours, b.neighbours);
    assert_eq!(a.simulated, b.simulated);
    assert!(a.simulations <= 60);
    assert!(a.history.len() >= 2, "nothing accepted: {:?}", a.history);
    // Each screening's first candidate has 9 runs, the others 6, and an accepted one 4 more
    // (unless the budget ran out first).
    for n in a.neighbours.iter().filter(|n| n.simulated.is_some()) {
        let runs = a.simulated[n.simulated.unwrap()].runs.len();
        let own = if n.rank == Some(0) { 9 } else { 6 };
        assert!(
            runs == own || (n.accepted && runs == own + 4),
            "{}: {runs} runs",
            n.change
        );
    }
    for h in &a.history[1..] {
        let m = a.simulated.iter().find(|m| m.machine == h.machine).unwrap();
        assert_eq!(h.runs, m.runs.len());
    }
    // Beyond the promising ones: every neighbour with an estimate is ranked (up to k), the
    // promising ones (positive gain) first.
    let first: Vec<_> = a.neighbours.iter().filter(|n| n.iteration == 0).collect();
    let ranked = first.iter().filter(|n| n.rank.is_some()).count();
    assert_eq!(ranked, first.len().min(6));
    let mut by_rank: Vec<_> = first.iter().filter(|n| n.rank.is_some()).collect();
    by_rank.sort_by_key(|n| n.rank);
    for w in by_rank.windows(2) {
        let g = |n: &&&pfsm_host::improve::NeighbourRecord| n.gain.unwrap_or(f64::NEG_INFINITY);
        assert!(g(&w[0]) >= g(&w[1]), "ranking out of order");
    }
    // Promising neighbours only: every candidate has a positive estimated gain.
    let mut s = small(60, 5, 4, 200);
    s.beyond_promising = false;
    let only = improve(&start, None, &s, None, &|_| {}).unwrap();
    for n in only.neighbours.iter().filter(|n| n.rank.is_some()) {
        assert!(
            n.gain.is_some_and(|g| g > 0.0),
            "{}: {:?}",
            n.change,
            n.gain
        );
    }
    // The loop with a smaller budget is still the start of the same loop.
    let shorter = run(2, 30);
    assert_eq!(
        shorter.simulated[..],
        a.simulated[..shorter.simulated.len()]
    );
}

#[test]
fn cli_writes_its_files_and_json() {
    let dir = scratch("files");
    let out = dir.join("out");
    let args = [
        "improve",
        "--fsm",
        HARMFUL,
        "--budget",
        "12",
        "--runs",
        "4",
        "--k",
        "2",
        "--robots",
        "3",
        "--length",
        "10s",
        "--seed",
        "2",
        "--resamples",
        "20",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ];
    let (code, stdout, stderr) = pfsm(&args);
    assert_eq!(code, 0, "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let best = report["best"].as_str().unwrap();
    parse(best).unwrap();
    assert!(report["best_mean"].is_number());
    assert!(report["simulations"].as_u64().unwrap() <= 12);
    assert!(!report["history"].as_array().unwrap().is_empty());
    assert_eq!(
        std::fs::read_to_string(out.join("best.txt"))
            .unwrap()
            .trim(),
        best
    );
    let neighbours = std::fs::read_to_string(out.join("neighbours.csv")).unwrap();
    assert!(neighbours.starts_with("iteration,neighbour,kind,change,estimate"));
    assert!(out.join("path.csv").exists());
    assert!(out.join("improve.json").exists());
    assert!(out.join("machines/m000/machine.txt").exists());
    assert!(out.join("machines/m000/run-000000.bin").exists());
    // The start machine's dumps, given back, are accepted as its behaviour data.
    let again = dir.join("again");
    let (code, _, stderr) = pfsm(&[
        "improve",
        "--fsm",
        HARMFUL,
        out.join("machines/m000").to_str().unwrap(),
        "--budget",
        "4",
        "--runs",
        "4",
        "--robots",
        "3",
        "--length",
        "10s",
        "--out",
        again.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_is_refused_before_any_simulation() {
    let dir = scratch("bad");
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    // An invalid machine string.
    let (code, _, stderr) = pfsm(&["improve", "--fsm", "--nstates 2 --s0 9", "--out", o]);
    assert_eq!(code, 2);
    assert!(stderr.contains("invalid machine"), "{stderr}");
    assert!(!out.exists());
    // A budget too small for the start machine's runs and one neighbour's.
    let (code, _, stderr) = pfsm(&["improve", "--fsm", CANONICAL, "--budget", "19", "--out", o]);
    assert_eq!(code, 2);
    assert!(stderr.contains("budget 19 is too small"), "{stderr}");
    assert!(!out.exists());
    // The first candidate's runs fewer than the others'; and a budget without room for them.
    let (code, _, stderr) = pfsm(&["improve", "--fsm", CANONICAL, "--top-runs", "3", "--out", o]);
    assert_eq!(code, 2);
    assert!(
        stderr.contains("--top-runs 3: fewer than --runs 10"),
        "{stderr}"
    );
    let (code, _, stderr) = pfsm(&[
        "improve",
        "--fsm",
        CANONICAL,
        "--top-runs",
        "20",
        "--budget",
        "29",
        "--out",
        o,
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains("need 30 simulated runs"), "{stderr}");
    assert!(!out.exists());
    // Dumps of another machine than --fsm.
    let dumps = dir.join("dumps");
    let (code, _, stderr) = pfsm(&[
        "simulate",
        "--fsm",
        CANONICAL,
        "--runs",
        "2",
        "--robots",
        "2",
        "--length",
        "2s",
        "--out",
        dumps.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let (code, _, stderr) = pfsm(&[
        "improve",
        "--fsm",
        HARMFUL,
        dumps.to_str().unwrap(),
        "--out",
        o,
    ]);
    assert_eq!(code, 2);
    assert!(stderr.contains("runs of another machine"), "{stderr}");
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&dir);
}
