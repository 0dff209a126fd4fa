//! One race: F-Race (Birattari et al. 2002) with irace's elitist rules (López-Ibáñez et al. 2016,
//! §3.4; irace's `race.R`).
//!
//! Candidates are evaluated instance after instance ("tasks", in the race's instance order).
//! From task `first_test` on, every `each_test` tasks, the alive candidates are compared on all
//! tasks so far: with three or more, the Friedman test and Conover's post-hoc comparison with the
//! best; with two, the Wilcoxon signed-rank test ([`statistics`]). Candidates found worse are
//! dropped.
//!
//! Elitist racing: elites of earlier races come with their results on earlier instances; the race
//! starts with `elitist_new_instances` new instances, then replays the earlier ones (elites are
//! not re-run where they already have a result), then continues with fresh ones. An elite is
//! protected from elimination until every earlier instance it was evaluated on has been replayed
//! (irace's per-candidate `is.elite` countdown). The race stops, in irace's order of checks:
//! - when at most `min_survival` candidates are alive and every earlier instance has been
//!   evaluated by some alive candidate;
//! - after a test, when the next `each_test` tasks would exceed the budget;
//! - after `elitist_limit` consecutive tests without elimination once no elite is protected;
//! - when the instances run out.
//!
//! Beyond irace, a task whose evaluations would exceed the budget is never started, so a race
//! never spends more than `max_experiments` evaluations whatever the state of the elites.
//!
//! Scores are maximised; the race stores cost = −score and follows irace's minimising code.

mod statistics;

/// How a race is run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RaceSettings {
    /// Task of the first elimination test (irace `firstTest`, default 5).
    pub first_test: usize,
    /// Tasks between tests (irace `eachTest`, default 1).
    pub each_test: usize,
    /// 1 − α of the tests (irace `confidence`, default 0.95).
    pub confidence: f64,
    /// The race ends when this many candidates or fewer are alive.
    pub min_survival: usize,
    /// Consecutive tests without elimination that end an elitist race (0: no limit).
    pub elitist_limit: usize,
    /// Evaluations the race may spend.
    pub max_experiments: u64,
    /// How the survivors are ordered at the end.
    pub ranking: Ranking,
}

/// How a race orders its survivors at the end (which becomes the elites' order: parent weights,
/// and the design's best machine).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Ranking {
    /// irace's `overall_ranks`: candidates evaluated on more instances first, then by rank sum
    /// within each group. An elitist race that stops before the new candidates have replayed
    /// every old instance so ranks every old elite, however poor, above every new candidate.
    #[default]
    Irace,
    /// Not irace: all survivors by rank sum over the instances they all share (irace's order
    /// when they share none), so a new candidate is compared with the elites on equal terms.
    Shared,
}

/// Why a race ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RaceStop {
    /// At most `min_survival` candidates are alive.
    MinSurvivors,
    /// The budget does not allow the next step.
    Budget,
    /// `elitist_limit` tests in a row eliminated nobody.
    NoElimination,
    /// Every instance of the race has been used.
    InstancesExhausted,
}

impl RaceStop {
    /// The name the files give it.
    pub fn name(self) -> &'static str {
        match self {
            RaceStop::MinSurvivors => "min-survivors",
            RaceStop::Budget => "budget",
            RaceStop::NoElimination => "no-elimination",
            RaceStop::InstancesExhausted => "instances-exhausted",
        }
    }
}

/// What a race ends with.
#[derive(Clone, Debug, PartialEq)]
pub struct RaceOutcome {
    /// Scores by task and candidate (`None`: not evaluated), the prior rows included.
    pub scores: Vec<Vec<Option<f64>>>,
    /// Which candidates survived.
    pub alive: Vec<bool>,
    /// The surviving candidates, best first (irace's `overall_ranks`: candidates evaluated on
    /// more tasks first, then by Friedman rank sum over the tasks they share; ties keep order).
    pub ranking: Vec<usize>,
    /// Evaluations spent.
    pub evaluations: u64,
    /// Why the race ended.
    pub stop: RaceStop,
}

/// Runs a race among `candidates` candidates.
///
/// `prior[task][candidate]` holds scores already known for the first tasks of the race (the
/// elites' results on earlier instances; rows of new instances are all `None`); empty for a race
/// without elites. `tasks` is the number of instances the race may use (`None`: unbounded).
/// `evaluate(task, candidates)` must return the scores of those candidates on that task's
/// instance, in the same order.
pub fn race<E>(
    settings: &RaceSettings,
    candidates: usize,
    prior: Vec<Vec<Option<f64>>>,
    tasks: Option<usize>,
    mut evaluate: impl FnMut(usize, &[usize]) -> Result<Vec<f64>, E>,
) -> Result<RaceOutcome, E> {
    let mut r = Race::new(settings, candidates, prior);
    let mut stop = RaceStop::InstancesExhausted;
    let mut task = 0usize;
    while tasks.is_none_or(|n| task < n) {
        let (alive, run) = r.to_run(task);
        if r.any_protected() && run.is_empty() {
            // Only elites with known results on this instance: nothing to run or test.
            count_down(&mut r.is_elite, &[]);
            task += 1;
            continue;
        }
        if let Some(why) = r.stop_before(task, &alive, &run) {
            stop = why;
            break;
        }
        let scores = evaluate(task, &run)?;
        r.record(task, &run, scores);
        r.test(task, &alive);
        r.protect_elites(task, &alive);
        task += 1;
    }
    Ok(r.finish(stop))
}

/// A race in progress: costs (−score) by task and candidate, who is alive, and irace's elitist
/// bookkeeping.
struct Race<'a> {
    settings: &'a RaceSettings,
    alpha: f64,
    /// True if the race started with elites' results.
    elitist: bool,
    costs: Vec<Vec<Option<f64>>>,
    alive: Vec<bool>,
    /// Countdown of earlier instances still to be replayed on which a candidate has a result.
    is_elite: Vec<usize>,
    used: u64,
    /// Consecutive tests without elimination once no elite is protected.
    no_elimination: usize,
}

impl<'a> Race<'a> {
    fn new(settings: &'a RaceSettings, candidates: usize, prior: Vec<Vec<Option<f64>>>) -> Self {
        let elitist = !prior.is_empty();
        let mut costs: Vec<Vec<Option<f64>>> = prior
            .into_iter()
            .map(|row| row.into_iter().map(|s| s.map(|s| -s)).collect())
            .collect();
        for row in &mut costs {
            row.resize(candidates, None);
        }
        let is_elite = (0..candidates)
            .map(|c| costs.iter().filter(|row| row[c].is_some()).count())
            .collect();
        Race {
            settings,
            alpha: 1.0 - settings.confidence,
            elitist,
            costs,
            alive: vec![true; candidates],
            is_elite,
            used: 0,
            no_elimination: 0,
        }
    }

    fn any_protected(&self) -> bool {
        self.is_elite.iter().any(|&e| e > 0)
    }

    /// The alive candidates, and those of them to run on `task` (while an elite is protected,
    /// not those whose result on it is known).
    fn to_run(&self, task: usize) -> (Vec<usize>, Vec<usize>) {
        let alive: Vec<usize> = (0..self.alive.len()).filter(|&c| self.alive[c]).collect();
        let run = if self.any_protected() {
            alive
                .iter()
                .copied()
                .filter(|&c| self.costs.get(task).is_none_or(|row| row[c].is_none()))
                .collect()
        } else {
            alive.clone()
        };
        (alive, run)
    }

    /// True once every earlier instance has a result from some alive candidate (always true
    /// in a race without elites).
    fn elite_instances_evaluated(&self) -> bool {
        !self.elitist
            || self
                .costs
                .iter()
                .all(|row| row.iter().zip(&self.alive).any(|(c, a)| *a && c.is_some()))
    }

    /// irace's stopping rules before running `task`, in irace's order, then this project's
    /// never-exceed-the-budget rule.
    fn stop_before(&self, task: usize, alive: &[usize], run: &[usize]) -> Option<RaceStop> {
        let s = self.settings;
        let current = task + 1;
        let evaluated = self.elite_instances_evaluated();
        if alive.len() <= s.min_survival && evaluated {
            return Some(RaceStop::MinSurvivors);
        }
        if current > s.first_test
            && (current - 1) % s.each_test == 0
            && self.used + (run.len() * s.each_test) as u64 > s.max_experiments
            && evaluated
        {
            return Some(RaceStop::Budget);
        }
        if self.elitist
            && s.elitist_limit != 0
            && self.no_elimination >= s.elitist_limit
            && evaluated
        {
            return Some(RaceStop::NoElimination);
        }
        if self.used + run.len() as u64 > s.max_experiments {
            return Some(RaceStop::Budget);
        }
        None
    }

    /// Stores the scores of `run` on `task` and counts down the protection of elites not run.
    fn record(&mut self, task: usize, run: &[usize], scores: Vec<f64>) {
        if self.costs.len() <= task {
            self.costs.push(vec![None; self.alive.len()]);
        }
        for (&c, s) in run.iter().zip(scores) {
            self.costs[task][c] = Some(-s);
        }
        self.used += run.len() as u64;
        let elites_run: Vec<usize> = run
            .iter()
            .copied()
            .filter(|&c| self.is_elite[c] > 0)
            .collect();
        count_down(&mut self.is_elite, &elites_run);
    }

    /// The elimination test after `task`, when one is due: Friedman and Conover with three or
    /// more alive, Wilcoxon with two.
    fn test(&mut self, task: usize, alive: &[usize]) {
        let s = self.settings;
        let current = task + 1;
        if current < s.first_test || current % s.each_test != 0 || alive.len() <= 1 {
            return;
        }
        let rows: Vec<Vec<f64>> = self.costs[..current]
            .iter()
            .map(|row| {
                alive
                    .iter()
                    .map(|&c| row[c].expect("alive candidates have every result so far"))
                    .collect()
            })
            .collect();
        let outcome = if alive.len() > 2 {
            statistics::friedman(&rows, self.alpha)
        } else {
            let (a, b): (Vec<f64>, Vec<f64>) = rows.iter().map(|r| (r[0], r[1])).unzip();
            statistics::wilcoxon(&a, &b, self.alpha)
        };
        for (&c, survives) in alive.iter().zip(outcome.survivors) {
            self.alive[c] = survives;
        }
    }

    /// Elitist racing: protected elites stay alive; once none is protected, tests without
    /// elimination are counted.
    fn protect_elites(&mut self, task: usize, alive_before: &[usize]) {
        if !self.elitist {
            return;
        }
        for (a, &e) in self.alive.iter_mut().zip(&self.is_elite) {
            *a |= e > 0;
        }
        let s = self.settings;
        let current = task + 1;
        if !self.any_protected() && current > s.first_test && current % s.each_test == 0 {
            let now = self.alive.iter().filter(|&&a| a).count();
            if now == alive_before.len() {
                self.no_elimination += 1;
            } else {
                self.no_elimination = 0;
            }
        }
    }

    fn finish(mut self, stop: RaceStop) -> RaceOutcome {
        // Instances nobody was evaluated on (new ones the race never reached) are not results.
        self.costs.retain(|row| row.iter().any(Option::is_some));
        let ranking = match self.settings.ranking {
            Ranking::Irace => overall_ranking(&self.costs, &self.alive),
            Ranking::Shared => shared_ranking(&self.costs, &self.alive)
                .unwrap_or_else(|| overall_ranking(&self.costs, &self.alive)),
        };
        let scores = self
            .costs
            .into_iter()
            .map(|row| row.into_iter().map(|c| c.map(|c| -c)).collect())
            .collect();
        RaceOutcome {
            scores,
            alive: self.alive,
            ranking,
            evaluations: self.used,
            stop,
        }
    }
}

/// irace's `update.is.elite`: every protected candidate not run on this task used up one of its
/// earlier instances.
fn count_down(is_elite: &mut [usize], run: &[usize]) {
    for (c, e) in is_elite.iter_mut().enumerate() {
        if *e > 0 && !run.contains(&c) {
            *e -= 1;
        }
    }
}

/// The alive candidates by Friedman rank sum over the tasks on which all of them have a result
/// (ties keep order); `None` if there is no such task.
fn shared_ranking(costs: &[Vec<Option<f64>>], alive: &[bool]) -> Option<Vec<usize>> {
    let which_alive: Vec<usize> = (0..alive.len()).filter(|&c| alive[c]).collect();
    let rows: Vec<Vec<f64>> = costs
        .iter()
        .filter_map(|row| which_alive.iter().map(|&c| row[c]).collect())
        .collect();
    if rows.is_empty() {
        return None;
    }
    let sums = statistics::rank_sums(&rows);
    let mut order: Vec<usize> = (0..which_alive.len()).collect();
    order.sort_by(|&a, &b| sums[a].total_cmp(&sums[b]));
    Some(order.into_iter().map(|i| which_alive[i]).collect())
}

/// irace's `overall_ranks` for the Friedman test: alive candidates grouped by number of tasks
/// evaluated (more first), each group ordered by rank sum over the tasks all its members share.
fn overall_ranking(costs: &[Vec<Option<f64>>], alive: &[bool]) -> Vec<usize> {
    let which_alive: Vec<usize> = (0..alive.len()).filter(|&c| alive[c]).collect();
    let count = |c: usize| costs.iter().filter(|row| row[c].is_some()).count();
    let mut counts: Vec<usize> = which_alive.iter().map(|&c| count(c)).collect();
    counts.sort_unstable_by(|a, b| b.cmp(a));
    counts.dedup();
    let mut ranking = Vec::with_capacity(which_alive.len());
    for k in counts {
        let group: Vec<usize> = which_alive
            .iter()
            .copied()
            .filter(|&c| count(c) == k)
            .collect();
        let rows: Vec<Vec<f64>> = costs
            .iter()
            .filter(|row| group.iter().all(|&c| row[c].is_some()))
            .map(|row| group.iter().map(|&c| row[c].expect("filtered")).collect())
            .collect();
        let sums = if rows.is_empty() {
            vec![0.0; group.len()]
        } else {
            statistics::rank_sums(&rows)
        };
        let mut order: Vec<usize> = (0..group.len()).collect();
        order.sort_by(|&a, &b| sums[a].total_cmp(&sums[b]));
        ranking.extend(order.into_iter().map(|i| group[i]));
    }
    ranking
}
