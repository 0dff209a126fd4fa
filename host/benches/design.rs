//! Design quality and speed: `pfsm design`'s iterated F-Race on the foraging mission (20 robots,
//! 120 s, controllers on the simulated boards directly, as `pfsm design` runs them), its best
//! elite measured on fresh runs.
//!
//! For every chosen budget and seed: one design (no dumps), then its best elite and the canonical
//! two-state machine on `--fresh` runs seeded 1,000,000, 1,000,001, … (seeds the design's 64-bit
//! seed stream practically never draws; any overlap is counted and reported). Each design's
//! result is appended to a JSON-lines file as soon as it is known, so an interrupted or partial
//! campaign still reports what it measured; `--summarise FILE` summarises such files.
//!
//! `--throughput SECONDS` instead runs a design of the first budget (e.g. 200,000) for that long
//! and reports runs per second and the wall time the whole budget would take at that rate
//! (an extrapolation: the design's bookkeeping grows with the budget, the runs dominate).
//!
//! ```sh
//! cargo bench -p pfsm-host --bench design -- --budgets 3000 --seeds 1-10 --jobs 2
//! cargo bench -p pfsm-host --bench design -- --budgets 200000 --throughput 300 --jobs 2
//! cargo bench -p pfsm-host --bench design -- --summarise target/design-bench.jsonl
//! ```

use std::collections::BTreeMap;
use std::fmt;
use std::fs::OpenOptions;
use std::io::Write as _;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use pfsm_host::design::race::Ranking;
use pfsm_host::design::{
    design, DesignError, DesignSettings, Evaluator, Simulator, Space, SpaceConfig,
};
use pfsm_shared::Machine;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sim_hal::{Mission, Mode, RunConfig};

/// The hand-made machine designs are compared with.
const CANONICAL: &str = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 \
                         --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12";
const FRESH_SEED: u64 = 1_000_000;

struct Options {
    budgets: Vec<u64>,
    seeds: Vec<u64>,
    fresh: usize,
    jobs: usize,
    out: PathBuf,
    throughput: Option<f64>,
    summarise: Vec<PathBuf>,
    /// irace `firstTest` (and so μ) of the designs; `None`: irace's default.
    first_test: Option<usize>,
    /// irace `nbIterations` of the designs; `None`: irace's default.
    iterations: Option<usize>,
    /// `--ranking shared`: races order survivors over their shared instances (not irace).
    ranking: Ranking,
    /// `--mutation RATE`: later candidates are mutants of their parents (not irace).
    mutation: Option<f64>,
    /// `--children MACHINE`: sample children of this parent instead of designing.
    children: Option<String>,
    /// The iteration the children are sampled in (the model updated `iteration − 1` times).
    iteration: usize,
    /// N_new of each model update.
    new: usize,
    /// Children to sample.
    count: usize,
}

fn usage(message: &str) -> ! {
    eprintln!(
        "error: {message}\nusage: design [--budgets 3000,10000] [--seeds 1-10|1,4,7] [--fresh 30] \
         [--jobs N] [--out FILE.jsonl] [--throughput SECONDS] [--summarise FILE...] \
         [--first-test N] [--iterations N] [--ranking irace|shared] [--mutation RATE] [--children MACHINE [--iteration 2] [--new 47] [--count 5000]]"
    );
    std::process::exit(2)
}

fn numbers(text: &str) -> Vec<u64> {
    let mut out = Vec::new();
    for part in text.split(',').filter(|p| !p.is_empty()) {
        let parse = |s: &str| {
            s.trim()
                .parse::<u64>()
                .unwrap_or_else(|_| usage(&format!("`{s}` is not a whole number")))
        };
        match part.split_once('-') {
            Some((a, b)) => out.extend(parse(a)..=parse(b)),
            None => out.push(parse(part)),
        }
    }
    out
}

fn options() -> Options {
    let mut o = Options {
        budgets: vec![3_000],
        seeds: (1..=10).collect(),
        fresh: 30,
        jobs: std::thread::available_parallelism().map_or(1, usize::from),
        out: PathBuf::from(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../target/design-bench.jsonl"
        )),
        throughput: None,
        summarise: Vec::new(),
        first_test: None,
        iterations: None,
        ranking: Ranking::Irace,
        mutation: None,
        children: None,
        iteration: 2,
        new: 47,
        count: 5000,
    };
    let mut args = std::env::args().skip(1).peekable();
    while let Some(arg) = args.next() {
        let mut value = || {
            args.next()
                .unwrap_or_else(|| usage(&format!("{arg} needs a value")))
        };
        match arg.as_str() {
            "--budgets" => o.budgets = numbers(&value()),
            "--seeds" => o.seeds = numbers(&value()),
            "--fresh" => o.fresh = numbers(&value()).first().copied().unwrap_or(30) as usize,
            "--jobs" => o.jobs = numbers(&value()).first().copied().unwrap_or(1).max(1) as usize,
            "--out" => o.out = PathBuf::from(value()),
            "--throughput" => {
                let v = value();
                o.throughput = Some(
                    v.parse()
                        .unwrap_or_else(|_| usage(&format!("`{v}` is not a number of seconds"))),
                )
            }
            "--summarise" => {
                o.summarise.push(PathBuf::from(value()));
                while let Some(more) = args.next_if(|a| !a.starts_with("--")) {
                    o.summarise.push(PathBuf::from(more));
                }
            }
            "--first-test" => o.first_test = numbers(&value()).first().map(|&n| n as usize),
            "--iterations" => o.iterations = numbers(&value()).first().map(|&n| n as usize),
            "--children" => o.children = Some(value()),
            "--mutation" => {
                let v = value();
                o.mutation = match v.parse::<f64>() {
                    Ok(r) if r > 0.0 && r <= 1.0 => Some(r),
                    _ => usage(&format!("--mutation {v}: expected a rate in (0, 1]")),
                }
            }
            "--ranking" => {
                o.ranking = match value().as_str() {
                    "irace" => Ranking::Irace,
                    "shared" => Ranking::Shared,
                    other => usage(&format!("--ranking {other}: expected irace or shared")),
                }
            }
            "--iteration" => o.iteration = numbers(&value()).first().copied().unwrap_or(2) as usize,
            "--new" => o.new = numbers(&value()).first().copied().unwrap_or(47) as usize,
            "--count" => o.count = numbers(&value()).first().copied().unwrap_or(5000) as usize,
            // `cargo bench` passes this to every bench target.
            "--bench" => {}
            other => usage(&format!("unknown argument `{other}`")),
        }
    }
    if o.budgets.is_empty() || o.seeds.is_empty() {
        usage("no budget or no seed chosen");
    }
    if o.first_test == Some(0) || o.iterations == Some(0) || o.iteration < 2 || o.new == 0 {
        usage("--first-test, --iterations and --new must be positive, --iteration at least 2");
    }
    o
}

/// This process's CPU time (user + system), if the platform reports it.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, var.sqrt())
}

/// Scores of `machine` on the fresh seeds.
fn fresh_scores(simulator: &Simulator, machine: &Machine, runs: usize) -> Vec<f64> {
    (0..runs)
        .into_par_iter()
        .map(|k| {
            simulator
                .evaluate(machine, FRESH_SEED + k as u64, k as u64)
                .unwrap_or_else(|e| panic!("fresh run {k}: {e}"))
        })
        .collect()
}

/// One design's measurement, as a line of the results file.
#[derive(Debug, Serialize, Deserialize)]
struct Record {
    budget: u64,
    /// The design's settings when not irace's defaults (e.g. `first-test 10`).
    #[serde(default)]
    variant: String,
    seed: u64,
    evaluations_used: u64,
    iterations: usize,
    candidates: usize,
    wall_seconds: f64,
    cpu_seconds: Option<f64>,
    jobs: usize,
    best: String,
    best_states: usize,
    best_race_mean: f64,
    best_race_runs: usize,
    fresh_runs: usize,
    fresh_mean: f64,
    fresh_sd: f64,
    canonical_fresh_mean: f64,
    /// Design runs seeded with one of the fresh seeds (should be 0).
    fresh_seed_overlap: usize,
}

fn run_designs(o: &Options, space: &Space, simulator: &Simulator) {
    let canonical = pfsm_shared::parse(CANONICAL).expect("the canonical machine parses");
    let canonical_scores = fresh_scores(simulator, &canonical, o.fresh);
    let canonical_mean = mean_sd(&canonical_scores).0;
    println!(
        "canonical machine on {} fresh runs: mean {canonical_mean:.2}",
        o.fresh
    );
    if let Some(dir) = o.out.parent() {
        let _ = std::fs::create_dir_all(dir);
    }
    for &budget in &o.budgets {
        for &seed in &o.seeds {
            let mut settings = DesignSettings::new(budget, seed);
            settings.jobs = o.jobs;
            settings.iterations = o.iterations.or(settings.iterations);
            if let Some(t) = o.first_test {
                settings.first_test = t;
            }
            settings.ranking = o.ranking;
            settings.mutation = o.mutation;
            let (wall, cpu) = (Instant::now(), cpu_seconds());
            let result = match design(space, simulator, &settings, |_| {}) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("budget {budget}, seed {seed}: {e}");
                    continue;
                }
            };
            let wall_seconds = wall.elapsed().as_secs_f64();
            let cpu_seconds = cpu.zip(cpu_seconds()).map(|(a, b)| b - a);
            let best = &result.elites[0];
            let scores = fresh_scores(simulator, &best.machine, o.fresh);
            let (fresh_mean, fresh_sd) = mean_sd(&scores);
            let fresh_end = FRESH_SEED + o.fresh as u64;
            let record = Record {
                budget,
                variant: variant(o),
                seed,
                evaluations_used: result.evaluations_used,
                iterations: result.iterations.len(),
                candidates: result.candidates.len(),
                wall_seconds,
                cpu_seconds,
                jobs: o.jobs,
                best: best.machine.to_string(),
                best_states: best.machine.len(),
                best_race_mean: best.mean_score,
                best_race_runs: best.evaluations,
                fresh_runs: o.fresh,
                fresh_mean,
                fresh_sd,
                canonical_fresh_mean: canonical_mean,
                fresh_seed_overlap: result
                    .evaluations
                    .iter()
                    .filter(|r| (FRESH_SEED..fresh_end).contains(&r.instance))
                    .count(),
            };
            println!(
                "budget {budget:>6} seed {seed:>3}: {} runs in {wall_seconds:.0} s, best {} states, \
                 race mean {:.2}, fresh mean {fresh_mean:.2} (sd {fresh_sd:.2})",
                result.evaluations_used, record.best_states, record.best_race_mean
            );
            let line = serde_json::to_string(&record).expect("plain data");
            let mut file = OpenOptions::new()
                .create(true)
                .append(true)
                .open(&o.out)
                .unwrap_or_else(|e| panic!("{}: {e}", o.out.display()));
            writeln!(file, "{line}").unwrap_or_else(|e| panic!("{}: {e}", o.out.display()));
        }
    }
}

/// How a design's settings differ from irace's defaults, for the results file.
fn variant(o: &Options) -> String {
    let mut parts = Vec::new();
    if let Some(t) = o.first_test {
        parts.push(format!("first-test {t}"));
    }
    if let Some(n) = o.iterations {
        parts.push(format!("iterations {n}"));
    }
    if o.ranking == Ranking::Shared {
        parts.push("ranking shared".to_string());
    }
    if let Some(r) = o.mutation {
        parts.push(format!("mutation {r}"));
    }
    parts.join(", ")
}

/// Prints `o.count` children of the parent machine `o.children`, sampled as irace does in
/// iteration `o.iteration` from a model initialised on the parent after the first race and
/// updated once per iteration since (N_new = `o.new`), one AutoMoDe string per line. Compared
/// with the children `scripts/irace/children.R` samples with irace 3.5's own functions.
fn children(o: &Options, space: &Space, parent: &str) {
    use pfsm_host::design::model::{sample_near, Model};
    use rand_core::SeedableRng;
    let machine = pfsm_shared::parse(parent).unwrap_or_else(|e| usage(&format!("--children: {e}")));
    let parent = space
        .configuration(&machine)
        .unwrap_or_else(|e| usage(&format!("--children: {e}")));
    let mut model = Model::initial(space, &parent);
    let iterations = (2.0 + (space.len() as f64).log2()).floor() as usize;
    for j in 2..=o.iteration {
        model.update(&parent, j, iterations.max(j), o.new, true);
    }
    let mut rng = rand_pcg::Pcg64::seed_from_u64(o.seeds[0]);
    let mut out = String::new();
    for _ in 0..o.count {
        let child = sample_near(space, &parent, &model, &mut rng);
        let m = space
            .machine(&child)
            .expect("the sampler produces valid configurations");
        out.push_str(&m.to_string());
        out.push('\n');
    }
    print!("{out}");
}

/// The evaluator of a throughput measurement: the simulator until the time is up, then an error
/// that ends the design.
struct Timed<'a> {
    simulator: &'a Simulator,
    until: Instant,
    /// Runs completed (a race step of 1,024 runs may not finish in the time).
    done: AtomicU64,
}

#[derive(Debug)]
struct TimeUp;

impl fmt::Display for TimeUp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "measurement time over")
    }
}

impl std::error::Error for TimeUp {}

impl Evaluator for Timed<'_> {
    type Error = TimeUp;

    fn evaluate(&self, machine: &Machine, instance: u64, evaluation: u64) -> Result<f64, TimeUp> {
        if Instant::now() >= self.until {
            return Err(TimeUp);
        }
        let score = self
            .simulator
            .evaluate(machine, instance, evaluation)
            .unwrap_or_else(|e| panic!("evaluation {evaluation}: {e}"));
        self.done.fetch_add(1, Ordering::Relaxed);
        Ok(score)
    }
}

fn throughput(o: &Options, space: &Space, simulator: &Simulator, seconds: f64) {
    let budget = o.budgets[0];
    let mut settings = DesignSettings::new(budget, o.seeds[0]);
    settings.jobs = o.jobs;
    let start = Instant::now();
    let cpu = cpu_seconds();
    let timed = Timed {
        simulator,
        until: start + Duration::from_secs_f64(seconds),
        done: AtomicU64::new(0),
    };
    let outcome = design(space, &timed, &settings, |_| {});
    let wall = start.elapsed().as_secs_f64();
    let cpu = cpu.zip(cpu_seconds()).map(|(a, b)| b - a);
    let used = match outcome {
        Err(DesignError::Evaluation { .. }) => timed.done.load(Ordering::Relaxed),
        Ok(r) => r.evaluations_used,
        Err(e) => panic!("{e}"),
    };
    let rate = used as f64 / wall;
    println!(
        "budget {budget}, seed {}, {} jobs: {used} runs in {wall:.1} s wall{} = {rate:.1} runs/s; \
         at this rate the whole budget takes {:.1} min (extrapolated from {:.1} % of it)",
        o.seeds[0],
        o.jobs,
        cpu.map_or(String::new(), |c| format!(
            " ({c:.1} s CPU, {:.2} ms CPU per run)",
            1000.0 * c / used.max(1) as f64
        )),
        budget as f64 / rate / 60.0,
        100.0 * used as f64 / budget as f64
    );
}

fn summarise(paths: &[PathBuf]) {
    let mut by_budget: BTreeMap<(u64, String), BTreeMap<u64, Record>> = BTreeMap::new();
    for path in paths {
        let text = std::fs::read_to_string(path)
            .unwrap_or_else(|e| usage(&format!("{}: {e}", path.display())));
        for (n, line) in text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty())
        {
            let r: Record = serde_json::from_str(line)
                .unwrap_or_else(|e| usage(&format!("{}:{}: {e}", path.display(), n + 1)));
            // A seed measured twice keeps its last measurement.
            by_budget
                .entry((r.budget, r.variant.clone()))
                .or_default()
                .insert(r.seed, r);
        }
    }
    println!("| budget | seeds | mean best elite (fresh) | min … max | above 24 | above canonical | canonical | mean wall (CPU) per design |");
    println!("|---|---|---|---|---|---|---|---|");
    for ((budget, variant), records) in &by_budget {
        let budget = if variant.is_empty() {
            budget.to_string()
        } else {
            format!("{budget} ({variant})")
        };
        let means: Vec<f64> = records.values().map(|r| r.fresh_mean).collect();
        let canonical = records
            .values()
            .map(|r| r.canonical_fresh_mean)
            .sum::<f64>()
            / means.len() as f64;
        let min = means.iter().cloned().fold(f64::INFINITY, f64::min);
        let max = means.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let wall = records.values().map(|r| r.wall_seconds).sum::<f64>() / means.len() as f64;
        let cpu: Vec<f64> = records.values().filter_map(|r| r.cpu_seconds).collect();
        println!(
            "| {budget} | {} ({}) | {:.2} | {min:.1} … {max:.1} | {} | {} | {canonical:.2} | {wall:.0} s ({}) |",
            means.len(),
            records.keys().map(u64::to_string).collect::<Vec<_>>().join(","),
            mean_sd(&means).0,
            means.iter().filter(|&&m| m > 24.0).count(),
            records.values().filter(|r| r.fresh_mean > r.canonical_fresh_mean).count(),
            if cpu.is_empty() {
                "–".to_string()
            } else {
                format!("{:.0} s", cpu.iter().sum::<f64>() / cpu.len() as f64)
            }
        );
    }
    let overlap: usize = by_budget
        .values()
        .flat_map(|r| r.values())
        .map(|r| r.fresh_seed_overlap)
        .sum();
    println!("design runs on a fresh seed: {overlap}");
}

fn main() {
    let o = options();
    if !o.summarise.is_empty() {
        summarise(&o.summarise);
        return;
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(o.jobs)
        .build_global()
        .expect("the first pool of this process");
    let space = Space::new(SpaceConfig::CHOCOLATE_6S).expect("Chocolate-6S");
    if let Some(parent) = &o.children {
        children(&o, &space, parent);
        return;
    }
    // As `pfsm design` runs by default: the same scores as firmware in the loop, sooner.
    let simulator = Simulator::new(RunConfig {
        mode: Mode::Direct,
        ..RunConfig::new(Mission::foraging())
    });
    match o.throughput {
        Some(seconds) => throughput(&o, &space, &simulator, seconds),
        None => run_designs(&o, &space, &simulator),
    }
}
