//! End to end: simulate the canonical foraging machine, estimate from its run dumps a parameter
//! change with a large effect, and compare with the changed machine's own simulated runs.
//!
//! The change: the probability of switching from exploration to phototaxis on a black floor
//! (a source) drops from 0.54 to 0.02, so robots that picked up an object rarely head for the nest.

use std::path::Path;

use pfsm_host::episode::DatasetBuilder;
use pfsm_host::estimate::{
    estimate, Estimator, Evidence, Likelihood, Modification, Setting, Target,
};
use pfsm_shared::{parse, Machine};
use sim_hal::{run, Mission, RunConfig};

const CANONICAL: &str = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 \
                         --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12";
/// Runs of each machine (20 robots, 1200 steps each).
const RUNS: u32 = 20;

fn mean_score(machine: &Machine, config: &RunConfig, seed: u64) -> f64 {
    (0..RUNS)
        .map(|r| {
            run(machine, config, r, seed + u64::from(r))
                .unwrap()
                .score()
        })
        .sum::<f64>()
        / f64::from(RUNS)
}

#[test]
fn a_large_parameter_change_is_estimated_towards_the_simulated_truth() {
    let behaviour = parse(CANONICAL).unwrap();
    let config = RunConfig::new(Mission::foraging());
    let mut builder = DatasetBuilder::new();
    for r in 0..RUNS {
        let outcome = run(&behaviour, &config, r, 1000 + u64::from(r)).unwrap();
        builder
            .add_bytes(Path::new(&format!("run{r}.bin")), &outcome.dump())
            .unwrap();
    }
    let data = builder.finish().unwrap();
    assert_eq!(data.episodes.len(), 20 * RUNS as usize);
    assert!(data.excluded.is_empty());

    let setting: Setting = "0.0.p=0.02".parse().unwrap();
    let target = Target::new(&behaviour, &Modification::Set(vec![setting])).unwrap();
    let estimation = estimate(&Evidence::new(&data), &target, Likelihood::Exact).unwrap();
    let truth = mean_score(&target.machine, &config, 1500);
    let naive = estimation.get(Estimator::Naive).score.unwrap();
    // The change matters: the simulated mean drops by more than a quarter.
    assert!(truth < 0.75 * naive, "truth {truth}, naive {naive}");

    // Eq. 5 with ordinary importance-sampling values moves from the naive estimate towards the
    // truth. (The self-normalised WIS and PWIS barely move here: with the per-robot reward F / n
    // shared by all robots of a run, normalising the weights leaves only the ranking of runs.)
    let ois = estimation.get(Estimator::Ois).score.unwrap();
    assert!(ois < naive, "ois {ois}, naive {naive}");
    assert!(
        (ois - truth).abs() < (naive - truth).abs(),
        "ois {ois}, truth {truth}, naive {naive}"
    );
    // Every episode keeps a non-zero weight (the change is supported), but few dominate.
    let d = estimation.get(Estimator::Ois).diagnostics.unwrap();
    assert_eq!(d.nonzero, d.episodes);
    assert!(d.effective_sample_size < d.episodes as f64 / 4.0, "{d:?}");
}
