//! Evaluating machines: the evaluator the design process calls, and the parallel runner that
//! gives the same results as a serial run.

use std::time::Instant;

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
}

/// One run to make.
pub(crate) struct Job<'a> {
    pub machine: &'a Machine,
    pub instance: u64,
    pub evaluation: u64,
}

/// A job's result and the seconds it took.
struct Done<R> {
    result: R,
    seconds: f64,
}

/// What one list of jobs cost: the core time its runs took and the core time the runner held,
/// the threads' waiting for the last run of the list included.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepTime {
    /// Seconds of the runs, summed over the jobs.
    pub busy: f64,
    /// Wall seconds of the list times the threads that ran it.
    pub held: f64,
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

    /// Runs `list` and returns the results in list order, with what the list cost. Which thread
    /// runs which job does not matter: rayon's indexed collect stores each result at its job's
    /// position.
    pub fn run_all<E: Evaluator>(
        &self,
        evaluator: &E,
        list: &[Job<'_>],
    ) -> (Vec<Result<f64, E::Error>>, StepTime) {
        let one = |j: &Job<'_>| {
            let start = Instant::now();
            let result = evaluator.evaluate(j.machine, j.instance, j.evaluation);
            Done {
                result,
                seconds: start.elapsed().as_secs_f64(),
            }
        };
        let start = Instant::now();
        let (done, threads) = match &self.pool {
            Some(pool) if list.len() > 1 => (
                pool.install(|| list.par_iter().with_max_len(1).map(one).collect::<Vec<_>>()),
                pool.current_num_threads(),
            ),
            // One job, or no pool: run here; a pool's other threads wait meanwhile.
            _ => (
                list.iter().map(one).collect::<Vec<_>>(),
                self.pool.as_ref().map_or(1, |p| p.current_num_threads()),
            ),
        };
        let time = StepTime {
            busy: done.iter().map(|d| d.seconds).sum(),
            held: start.elapsed().as_secs_f64() * threads as f64,
        };
        (done.into_iter().map(|d| d.result).collect(), time)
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
            .run_all(&serial, &jobs)
            .0
            .into_iter()
            .map(|r| r.unwrap())
            .collect();
        for threads in [2, 3, 8] {
            let e = Seeded {
                calls: AtomicUsize::new(0),
            };
            let (done, time) = Runner::new(threads).run_all(&e, &jobs);
            let got: Vec<f64> = done.into_iter().map(|r| r.unwrap()).collect();
            assert_eq!(got, expected, "{threads} threads");
            assert!(time.busy >= 0.0 && time.busy <= time.held, "{time:?}");
            assert_eq!(e.calls.load(Ordering::Relaxed), jobs.len());
        }
    }
}
