//! Evaluating machines: the evaluator the design process calls, and the parallel runner that
//! gives the same results as a serial run.

use pfsm_shared::Machine;
use rayon::prelude::*;
use rayon::{ThreadPool, ThreadPoolBuilder};

/// Runs a machine once and scores it (higher is better). The design process calls it from several
/// threads at once when `jobs > 1`, so it must be `Sync`; it must depend only on its arguments
/// for a design to be reproducible.
pub trait Evaluator: Sync {
    /// Why an evaluation can fail (e.g. the simulator could not write the run's dump).
    type Error: std::error::Error + Send + 'static;

    /// Scores `machine` on `instance` (the run's seed); `evaluation` is the run's global index in
    /// the design (0, 1, 2, ... in the order the design decided the runs), e.g. to name its dump.
    fn evaluate(
        &self,
        machine: &Machine,
        instance: u64,
        evaluation: u64,
    ) -> Result<f64, Self::Error>;

    /// Whether [`Evaluator::run_ahead`] is worth calling: a run made ahead answers a later
    /// [`Evaluator::evaluate`] of the same machine and instance, with the same score, without
    /// running again. Then a thread that would wait for the others at the end of a step runs a
    /// job the design will likely ask for next (nothing else changes: not the scores, not the
    /// design).
    fn runs_ahead(&self) -> bool {
        false
    }

    /// Runs `machine` on `instance` now, for a later evaluation (only called when
    /// [`Evaluator::runs_ahead`] is true). A failure is dropped: the later evaluation, if it
    /// comes, meets it again.
    fn run_ahead(&self, _machine: &Machine, _instance: u64) {}
}

/// One run to make.
pub(crate) struct Job<'a> {
    pub machine: &'a Machine,
    pub instance: u64,
    pub evaluation: u64,
}

/// A run the design will likely ask for next: a candidate still in the race on the race's next
/// instance.
pub(crate) struct Ahead<'a> {
    pub machine: &'a Machine,
    pub instance: u64,
}

/// Runs lists of jobs on a fixed number of threads (a rayon pool of its own, so a design's
/// parallelism is what its settings say whatever else the process runs).
pub(crate) struct Runner {
    /// `None`: serial, on the caller's thread.
    pool: Option<ThreadPool>,
}

impl Runner {
    /// A runner with `jobs` threads (1 or 0: serial). Falls back to serial if the threads
    /// cannot be started: the results are the same, only slower.
    pub fn new(jobs: usize) -> Runner {
        let pool = (jobs > 1)
            .then(|| ThreadPoolBuilder::new().num_threads(jobs).build().ok())
            .flatten();
        Runner { pool }
    }

    /// Threads that run jobs at once.
    pub fn threads(&self) -> usize {
        self.pool
            .as_ref()
            .map_or(1, ThreadPool::current_num_threads)
    }

    /// Runs `list` and returns the results in list order. Which thread runs which job does not
    /// matter: rayon's indexed collect stores each result at its job's position.
    ///
    /// When the evaluator [runs ahead](Evaluator::runs_ahead) and the list does not fill the
    /// last round of the threads, the first of `ahead` fill it: they cost no time, since a
    /// thread would otherwise wait for the others.
    pub fn run_all<E: Evaluator>(
        &self,
        evaluator: &E,
        list: &[Job<'_>],
        ahead: &[Ahead<'_>],
    ) -> Vec<Result<f64, E::Error>> {
        let one = |j: &Job<'_>| evaluator.evaluate(j.machine, j.instance, j.evaluation);
        let threads = self.threads();
        let idle = (threads - list.len() % threads) % threads;
        let ahead = if evaluator.runs_ahead() {
            &ahead[..idle.min(ahead.len())]
        } else {
            &[]
        };
        match &self.pool {
            Some(pool) if list.len() + ahead.len() > 1 => pool.install(|| {
                let mut results = (0..list.len() + ahead.len())
                    .into_par_iter()
                    .with_max_len(1)
                    .map(|k| match list.get(k) {
                        Some(job) => Some(one(job)),
                        None => {
                            let a = &ahead[k - list.len()];
                            evaluator.run_ahead(a.machine, a.instance);
                            None
                        }
                    })
                    .collect::<Vec<_>>();
                results.truncate(list.len());
                results.into_iter().flatten().collect()
            }),
            _ => list.iter().map(one).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::convert::Infallible;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// Scores a run by its seed and index, and counts the threads it ran on.
    struct Seeded {
        calls: AtomicUsize,
    }

    impl Evaluator for Seeded {
        type Error = Infallible;
        fn evaluate(&self, m: &Machine, instance: u64, evaluation: u64) -> Result<f64, Infallible> {
            self.calls.fetch_add(1, Ordering::Relaxed);
            Ok((instance % 97) as f64 + evaluation as f64 / 1000.0 + m.len() as f64)
        }
    }

    #[test]
    fn results_come_back_in_job_order_for_any_number_of_threads() {
        let machine = pfsm_shared::parse("--nstates 1 --s0 1").unwrap();
        let jobs: Vec<Job<'_>> = (0..500u64)
            .map(|k| Job {
                machine: &machine,
                instance: k * 7919,
                evaluation: k,
            })
            .collect();
        let serial = Seeded {
            calls: AtomicUsize::new(0),
        };
        let expected: Vec<f64> = Runner::new(1)
            .run_all(&serial, &jobs, &[])
            .into_iter()
            .map(|r| r.unwrap())
            .collect();
        for threads in [2, 3, 8] {
            let e = Seeded {
                calls: AtomicUsize::new(0),
            };
            let got: Vec<f64> = Runner::new(threads)
                .run_all(&e, &jobs, &[])
                .into_iter()
                .map(|r| r.unwrap())
                .collect();
            assert_eq!(got, expected, "{threads} threads");
            assert_eq!(e.calls.load(Ordering::Relaxed), jobs.len());
        }
    }

    /// Counts runs made ahead; runs ahead when asked to.
    struct CountsAhead {
        ahead: bool,
        made: AtomicUsize,
    }

    impl Evaluator for CountsAhead {
        type Error = Infallible;
        fn evaluate(&self, _: &Machine, instance: u64, _: u64) -> Result<f64, Infallible> {
            Ok(instance as f64)
        }
        fn runs_ahead(&self) -> bool {
            self.ahead
        }
        fn run_ahead(&self, _: &Machine, _: u64) {
            self.made.fetch_add(1, Ordering::Relaxed);
        }
    }

    #[test]
    fn runs_ahead_only_on_threads_that_would_wait() {
        let machine = pfsm_shared::parse("--nstates 1 --s0 1").unwrap();
        let jobs = |n: u64| -> Vec<Job<'_>> {
            (0..n)
                .map(|k| Job {
                    machine: &machine,
                    instance: k,
                    evaluation: k,
                })
                .collect()
        };
        let offered: Vec<Ahead<'_>> = (0..4)
            .map(|k| Ahead {
                machine: &machine,
                instance: 100 + k,
            })
            .collect();
        // (threads, jobs, evaluator runs ahead) → runs made ahead.
        let cases = [
            (2, 3, true, 1),
            (2, 1, true, 1),
            (2, 4, true, 0),
            (3, 4, true, 2),
            (8, 1, true, 4),
            (1, 3, true, 0),
            (2, 3, false, 0),
        ];
        for (threads, n, ahead, expected) in cases {
            let e = CountsAhead {
                ahead,
                made: AtomicUsize::new(0),
            };
            let got: Vec<f64> = Runner::new(threads)
                .run_all(&e, &jobs(n), &offered)
                .into_iter()
                .map(|r| r.unwrap())
                .collect();
            let want: Vec<f64> = (0..n).map(|k| k as f64).collect();
            assert_eq!(got, want, "{threads} threads, {n} jobs");
            assert_eq!(
                e.made.load(Ordering::Relaxed),
                expected,
                "{threads} threads, {n} jobs, ahead {ahead}"
            );
        }
    }
}
