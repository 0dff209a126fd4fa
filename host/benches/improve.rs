//! `pfsm improve`'s comparison: OPE screening against random screening, on the ten exp1 foraging
//! machines of AutoMoDe (`data/automode-fsms/exp1_fsm_epuck_foraging.txt`) and ten designs of
//! `pfsm design --budget 3000 --sampler irace` (`data/improve/designs.txt`), measured on fresh runs.
//!
//! A case is one start machine, one screen and one seed: the loop runs with the largest budget
//! (no dumps given: the start machine's runs are simulated first and counted), and since nothing
//! the loop decides depends on its budget, the result at each smaller budget is the first
//! `budget` simulations of that run (the machine current after them). Every machine of the
//! accepted path, the start included, is then run `--fresh` times at seeds
//! `pfsm_host::improve::run_seed(FRESH_SEED, i)`, the same for every machine, which the loops
//! never use (their seeds come from seeds 1, 2, 3, ...). The gain at a budget is the fresh mean
//! of the machine current at that budget minus the start's.
//!
//! Each case is appended to a JSON-lines file as soon as it is done, and cases already in the
//! file are skipped, so a campaign can be stopped, resumed and summarised honestly at any
//! point: `--summarise FILE` prints the comparison over the cases present for both screens.
//!
//! ```sh
//! cargo bench -p pfsm-host --bench improve -- --sets exp1,design --seeds 1-3 --jobs 2
//! cargo bench -p pfsm-host --bench improve -- --sets exp1 --machines 0-4 --seeds 1
//! cargo bench -p pfsm-host --bench improve -- --summarise target/improve-bench.jsonl
//! ```

use std::collections::{BTreeMap, HashMap};
use std::fs::OpenOptions;
use std::io::Write as _;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use pfsm_host::estimate::IntervalSettings;
use pfsm_host::improve::acceptance::p_greater;
use pfsm_host::improve::{improve, run_seed, Outcome, Screen, Settings};
use pfsm_shared::Machine;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sim_hal::{Mission, RunConfig};

/// Seed stream of the fresh runs.
const FRESH_SEED: u64 = 0xF4E5_5EED;
const EXP1: &str = "data/automode-fsms/exp1_fsm_epuck_foraging.txt";
const DESIGNS: &str = "data/improve/designs.txt";

struct Options {
    sets: Vec<String>,
    machines: Option<Vec<u64>>,
    screens: Vec<Screen>,
    seeds: Vec<u64>,
    budgets: Vec<u64>,
    runs: u32,
    top_runs: Option<u32>,
    beyond_promising: bool,
    reference_runs: u32,
    k: usize,
    fresh: usize,
    resamples: usize,
    jobs: usize,
    out: PathBuf,
    summarise: Vec<PathBuf>,
}

fn usage(message: &str) -> ! {
    eprintln!(
        "error: {message}\nusage: improve [--sets exp1,design] [--machines 0-9] \
         [--screens ope,random] [--seeds 1-3] [--budgets 100,200,400] [--runs 10] [--top-runs R] \
         [--promising-only] [--reference-runs R] [--k 20] [--fresh 30] [--resamples 0] [--jobs N] [--out FILE.jsonl] [--summarise FILE...]"
    );
    std::process::exit(2)
}

fn numbers(text: &str) -> Vec<u64> {
    let mut out = Vec::new();
    for part in text.split(',').filter(|p| !p.is_empty()) {
        let bad = || usage(&format!("`{part}` is not a number or a range a-b"));
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b): (u64, u64) = (
                    a.parse().unwrap_or_else(|_| bad()),
                    b.parse().unwrap_or_else(|_| bad()),
                );
                out.extend(a..=b);
            }
            None => out.push(part.parse().unwrap_or_else(|_| bad())),
        }
    }
    out
}

fn options() -> Options {
    let mut o = Options {
        sets: vec!["exp1".into(), "design".into()],
        machines: None,
        screens: vec![Screen::Ope, Screen::Random],
        seeds: vec![1, 2, 3],
        budgets: vec![100, 200, 400],
        runs: 10,
        top_runs: None,
        beyond_promising: true,
        reference_runs: 0,
        k: 20,
        fresh: 30,
        resamples: 0,
        jobs: 0,
        out: PathBuf::from("target/improve-bench.jsonl"),
        summarise: Vec::new(),
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || {
            args.next()
                .unwrap_or_else(|| usage(&format!("{a} needs a value")))
        };
        let count = |v: String| {
            v.parse()
                .unwrap_or_else(|_| usage(&format!("{v}: not a count")))
        };
        match a.as_str() {
            "--bench" => {}
            "--sets" => o.sets = value().split(',').map(String::from).collect(),
            "--machines" => o.machines = Some(numbers(&value())),
            "--screens" => {
                o.screens = value()
                    .split(',')
                    .map(|s| match s {
                        "ope" => Screen::Ope,
                        "random" => Screen::Random,
                        _ => usage(&format!("unknown screen `{s}`")),
                    })
                    .collect()
            }
            "--seeds" => o.seeds = numbers(&value()),
            "--budgets" => o.budgets = numbers(&value()),
            "--runs" => o.runs = count(value()) as u32,
            "--top-runs" => o.top_runs = Some(count(value()) as u32),
            "--beyond-promising" => o.beyond_promising = true,
            "--promising-only" => o.beyond_promising = false,
            "--reference-runs" => o.reference_runs = count(value()) as u32,
            "--k" => o.k = count(value()),
            "--fresh" => o.fresh = count(value()),
            "--resamples" => o.resamples = count(value()),
            "--jobs" => o.jobs = count(value()),
            "--out" => o.out = PathBuf::from(value()),
            "--summarise" => o.summarise.push(PathBuf::from(value())),
            _ if a.starts_with("--") => usage(&format!("unknown option {a}")),
            _ => o.summarise.push(PathBuf::from(a)),
        }
    }
    o.budgets.sort_unstable();
    if o.budgets.is_empty() {
        usage("no budget");
    }
    o
}

/// The machines of a set, one per line (blank and `#` lines skipped), from the workspace root.
fn machines(set: &str) -> Vec<Machine> {
    let file = match set {
        "exp1" => EXP1,
        "design" => DESIGNS,
        _ => usage(&format!("unknown set `{set}` (exp1, design)")),
    };
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(file);
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| usage(&format!("cannot read {}: {e}", path.display())));
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|(i, l)| {
            pfsm_shared::parse(l.trim()).unwrap_or_else(|e| {
                usage(&format!(
                    "{}:{}: invalid machine: {e}",
                    path.display(),
                    i + 1
                ))
            })
        })
        .collect()
}

/// One machine of a case's accepted path.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct PathStep {
    machine: String,
    change: Option<String>,
    /// Simulations spent when it became current.
    simulations: u64,
    own_mean: f64,
    fresh_mean: f64,
    /// One-sided Mann–Whitney p of "its fresh runs score lower than the previous machine's".
    fresh_p_worse: Option<f64>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
struct AtBudget {
    budget: u64,
    steps: usize,
    gain: f64,
    machine: String,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
struct Case {
    set: String,
    index: usize,
    screen: String,
    seed: u64,
    budget: u64,
    runs: u32,
    /// Runs of each screening's first candidate (absent in lines of older benches: `runs`).
    #[serde(default)]
    top_runs: Option<u32>,
    /// Ope went on down the ranking past the promising neighbours (absent: it did not).
    #[serde(default)]
    beyond_promising: bool,
    /// Runs added to each accepted machine's (absent: none).
    #[serde(default)]
    reference_runs: u32,
    k: usize,
    fresh: usize,
    simulations: u64,
    stop: String,
    path: Vec<PathStep>,
    budgets: Vec<AtBudget>,
    seconds: f64,
}

fn config() -> RunConfig {
    RunConfig::new(Mission::foraging())
}

/// Fresh-run mean and scores of a machine, cached by its string.
struct Fresh {
    runs: usize,
    cache: Mutex<HashMap<String, Vec<f64>>>,
}

impl Fresh {
    fn scores(&self, m: &Machine) -> Vec<f64> {
        let key = m.to_string();
        if let Some(s) = self.cache.lock().unwrap().get(&key) {
            return s.clone();
        }
        let c = config();
        let scores: Vec<f64> = (0..self.runs as u64)
            .into_par_iter()
            .map(|i| {
                sim_hal::run(m, &c, i as u32, run_seed(FRESH_SEED, i))
                    .expect("a fresh run")
                    .score()
            })
            .collect();
        self.cache.lock().unwrap().insert(key, scores.clone());
        scores
    }
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

fn case(
    o: &Options,
    fresh: &Fresh,
    set: &str,
    index: usize,
    start: &Machine,
    screen: Screen,
    seed: u64,
) -> Case {
    let t0 = Instant::now();
    let budget = *o.budgets.last().expect("checked");
    let mut s = Settings::new(budget, seed, config());
    s.screen = screen;
    s.runs = o.runs;
    s.top_runs = o.top_runs;
    s.beyond_promising = o.beyond_promising;
    s.reference_runs = o.reference_runs;
    s.k = o.k;
    s.jobs = o.jobs;
    s.interval = (o.resamples > 0).then_some(IntervalSettings {
        resamples: o.resamples,
        level: 0.95,
        seed: 1,
        ..Default::default()
    });
    let outcome: Outcome = improve(start, None, &s, None, &|_| {}).expect("the loop runs");
    let mut path: Vec<PathStep> = Vec::new();
    let mut previous: Option<Vec<f64>> = None;
    for h in &outcome.history {
        let f = fresh.scores(&h.machine);
        path.push(PathStep {
            machine: h.machine.to_string(),
            change: h.change.map(|c| c.to_string()),
            simulations: h.simulations,
            own_mean: h.mean,
            fresh_mean: mean(&f),
            fresh_p_worse: previous.as_ref().and_then(|p| p_greater(p, &f).ok()),
        });
        previous = Some(f);
    }
    let budgets = o
        .budgets
        .iter()
        .map(|&b| {
            let last = path.iter().rposition(|p| p.simulations <= b).unwrap_or(0);
            AtBudget {
                budget: b,
                steps: last,
                gain: path[last].fresh_mean - path[0].fresh_mean,
                machine: path[last].machine.clone(),
            }
        })
        .collect();
    Case {
        set: set.to_string(),
        index,
        screen: screen.name().to_string(),
        seed,
        budget,
        runs: o.runs,
        top_runs: o.top_runs,
        beyond_promising: o.beyond_promising,
        reference_runs: o.reference_runs,
        k: o.k,
        fresh: o.fresh,
        simulations: outcome.simulations,
        stop: outcome.stop.name().to_string(),
        path,
        budgets,
        seconds: t0.elapsed().as_secs_f64(),
    }
}

fn key(c: &Case) -> (String, usize, String, u64, u64) {
    (c.set.clone(), c.index, c.screen.clone(), c.seed, c.budget)
}

fn read(files: &[PathBuf]) -> Vec<Case> {
    let mut out = Vec::new();
    for f in files {
        let Ok(text) = std::fs::read_to_string(f) else {
            continue;
        };
        for (i, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            match serde_json::from_str::<Case>(line) {
                Ok(c) => out.push(c),
                Err(e) => eprintln!("{}:{}: skipped: {e}", f.display(), i + 1),
            }
        }
    }
    out
}

/// The fresh gain of a case's machine after `s` simulations.
fn gain_at(c: &Case, s: u64) -> f64 {
    let last = c.path.iter().rposition(|p| p.simulations <= s).unwrap_or(0);
    c.path[last].fresh_mean - c.path[0].fresh_mean
}

/// Summarises the cases of `files` within `o`'s sets, machines and seeds; a later file's case
/// replaces an earlier one's for the same start, seed and screen (so a variant's ope lines can
/// be compared with an earlier file's random lines).
fn summarise(o: &Options, files: &[PathBuf]) {
    let cases: Vec<Case> = read(files)
        .into_iter()
        .filter(|c| {
            o.sets.contains(&c.set)
                && o.seeds.contains(&c.seed)
                && o.machines
                    .as_ref()
                    .is_none_or(|m| m.contains(&(c.index as u64)))
        })
        .collect();
    // Only starts (set, index, seed) present under both screens are compared.
    let mut by: BTreeMap<(String, usize, u64), BTreeMap<String, Case>> = BTreeMap::new();
    for c in cases {
        by.entry((c.set.clone(), c.index, c.seed))
            .or_default()
            .insert(c.screen.clone(), c);
    }
    by.retain(|_, v| v.contains_key("ope") && v.contains_key("random"));
    let pairs: Vec<&BTreeMap<String, Case>> = by.values().collect();
    if pairs.is_empty() {
        println!("no start machine has both screens' cases yet");
        return;
    }
    let sets: BTreeMap<&str, usize> = by.keys().fold(BTreeMap::new(), |mut m, k| {
        *m.entry(k.0.as_str()).or_default() += 1;
        m
    });
    println!(
        "{} paired cases (start machine × seed): {sets:?}",
        pairs.len()
    );
    let budgets: Vec<u64> = pairs[0]["ope"].budgets.iter().map(|b| b.budget).collect();
    println!("\n| budget | ope mean gain | random mean gain | ratio ope/random | ope better in | mean simulations used (ope / random) |");
    println!("|---|---|---|---|---|---|");
    for (bi, &b) in budgets.iter().enumerate() {
        let g = |screen: &str| -> Vec<f64> {
            pairs.iter().map(|p| p[screen].budgets[bi].gain).collect()
        };
        let (ope, random) = (g("ope"), g("random"));
        let better = ope.iter().zip(&random).filter(|(a, b)| a > b).count();
        let used = |screen: &str| {
            mean(
                &pairs
                    .iter()
                    .map(|p| p[screen].simulations.min(b) as f64)
                    .collect::<Vec<_>>(),
            )
        };
        println!(
            "| {b} | {:.3} ± {:.3} | {:.3} ± {:.3} | {} | {better} of {} | {:.0} / {:.0} |",
            mean(&ope),
            se(&ope),
            mean(&random),
            se(&random),
            ratio(mean(&ope), mean(&random)),
            pairs.len(),
            used("ope"),
            used("random"),
        );
    }
    let top = *budgets.last().expect("a budget");
    let target = mean(
        &pairs
            .iter()
            .map(|p| gain_at(&p["random"], top))
            .collect::<Vec<_>>(),
    );
    let runs = pairs[0]["ope"].runs as u64;
    let reach = (1..=top / runs).map(|i| i * runs).find(|&s| {
        mean(
            &pairs
                .iter()
                .map(|p| gain_at(&p["ope"], s))
                .collect::<Vec<_>>(),
        ) >= target
    });
    match reach {
        Some(s) => println!(
            "\nrandom@{top} mean gain {target:.3}: ope reaches it (mean over the cases) after {s} simulations, {:.2}× fewer",
            top as f64 / s as f64
        ),
        None => println!("\nrandom@{top} mean gain {target:.3}: ope does not reach it within {top} simulations"),
    }
    for screen in ["ope", "random"] {
        let mut stops: BTreeMap<&str, usize> = BTreeMap::new();
        for p in &pairs {
            *stops.entry(p[screen].stop.as_str()).or_default() += 1;
        }
        println!("{screen}: stops {stops:?}");
    }
    for screen in ["ope", "random"] {
        // Every accepted change: (machine before, machine after).
        let changes: Vec<(&PathStep, &PathStep)> = pairs
            .iter()
            .flat_map(|p| p[screen].path.windows(2).map(|w| (&w[0], &w[1])))
            .collect();
        let lower = changes
            .iter()
            .filter(|(before, after)| after.fresh_mean < before.fresh_mean)
            .count();
        let significant = changes
            .iter()
            .filter(|(_, after)| after.fresh_p_worse.is_some_and(|p| p < 0.05))
            .count();
        println!(
            "{screen}: {} accepted changes; fresh mean lower after {lower} ({}); significantly worse (one-sided Mann–Whitney, α = 0.05) after {significant} ({})",
            changes.len(),
            share(lower, changes.len()),
            share(significant, changes.len()),
        );
    }
}

fn share(a: usize, n: usize) -> String {
    if n == 0 {
        "—".into()
    } else {
        format!("{:.1}%", 100.0 * a as f64 / n as f64)
    }
}

fn ratio(a: f64, b: f64) -> String {
    if b > 0.0 {
        format!("{:.2}", a / b)
    } else {
        format!("undefined (random's gain {b:.3} ≤ 0)")
    }
}

/// Standard error of the mean.
fn se(x: &[f64]) -> f64 {
    if x.len() < 2 {
        return 0.0;
    }
    let m = mean(x);
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64 / x.len() as f64).sqrt()
}

fn main() {
    let o = options();
    if !o.summarise.is_empty() {
        summarise(&o, &o.summarise);
        return;
    }
    let done: Vec<_> = read(std::slice::from_ref(&o.out)).iter().map(key).collect();
    let fresh = Fresh {
        runs: o.fresh,
        cache: Mutex::new(HashMap::new()),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(o.jobs)
        .build()
        .expect("worker threads");
    let sets: Vec<(String, Vec<Machine>)> =
        o.sets.iter().map(|s| (s.clone(), machines(s))).collect();
    // Seed-major, so that a stopped campaign holds whole seeds of every machine and screen.
    for &seed in &o.seeds {
        for (set, list) in &sets {
            for (index, start) in list.iter().enumerate() {
                if o.machines
                    .as_ref()
                    .is_some_and(|m| !m.contains(&(index as u64)))
                {
                    continue;
                }
                for &screen in &o.screens {
                    let k = (
                        set.clone(),
                        index,
                        screen.name().to_string(),
                        seed,
                        *o.budgets.last().unwrap(),
                    );
                    if done.contains(&k) {
                        continue;
                    }
                    let c = pool.install(|| case(&o, &fresh, set, index, start, screen, seed));
                    let line = serde_json::to_string(&c).expect("JSON");
                    let mut f = OpenOptions::new()
                        .create(true)
                        .append(true)
                        .open(&o.out)
                        .unwrap_or_else(|e| {
                            usage(&format!("cannot write {}: {e}", o.out.display()))
                        });
                    writeln!(f, "{line}").expect("append a case");
                    eprintln!(
                        "{set} {index} {} seed {seed}: {} simulations, {} accepted, gain@{} {:.2}, {:.0} s",
                        screen.name(),
                        c.simulations,
                        c.path.len() - 1,
                        c.budget,
                        c.budgets.last().map_or(0.0, |b| b.gain),
                        c.seconds
                    );
                }
            }
        }
    }
    summarise(&o, std::slice::from_ref(&o.out));
}
