//! The model with behaviours run alone in the simulator (`estimate::world`), on simulated runs of
//! the canonical machine.

use std::path::Path;

use pfsm_host::episode::{Dataset, DatasetBuilder};
use pfsm_host::estimate::world::{self, World, WorldSource};
use pfsm_host::estimate::{
    evaluate, Estimation, Estimator, Evidence, Likelihood, Modification, Setting, Target,
};
use pfsm_shared::parse;

const CANONICAL: &str = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 \
                         --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12";

/// `runs` foraging runs of `machine`, seeded from `seed`.
fn simulated(machine: &str, runs: u32, seed: u64) -> Dataset {
    let machine = parse(machine).unwrap();
    let config = sim_hal::RunConfig::new(sim_hal::Mission::foraging());
    let mut builder = DatasetBuilder::new();
    for r in 0..runs {
        let outcome = sim_hal::run(&machine, &config, r, seed + u64::from(r)).unwrap();
        builder
            .add_bytes(Path::new(&format!("run{r}.bin")), &outcome.dump())
            .unwrap();
    }
    builder.finish().unwrap()
}

fn data() -> Dataset {
    simulated(CANONICAL, 4, 40)
}

fn with_world(data: &Dataset) -> Evidence {
    let mut evidence = Evidence::new(data);
    evidence.world = World::of(data, WorldSource::Simulated).unwrap();
    evidence
}

fn score(e: &Estimation, method: Estimator) -> f64 {
    match e.get(method).score {
        Ok(v) => v,
        Err(why) => panic!("{method}: {why}"),
    }
}

fn set(text: &str) -> Modification {
    Modification::Set(vec![text.parse::<Setting>().unwrap()])
}

#[test]
fn the_alone_runs_are_one_per_state_and_the_same_for_the_same_data() {
    let data = data();
    let a = World::simulate(&data, world::SEED).unwrap();
    let b = World::simulate(&data, world::SEED).unwrap();
    assert_eq!(a.alone.len(), 2);
    assert_eq!(a, b);
    // Another seed, other runs.
    assert_ne!(a, World::simulate(&data, world::SEED + 1).unwrap());
    assert_eq!(World::of(&data, WorldSource::Traces).unwrap(), None);
}

#[test]
fn the_behaviour_itself_still_gives_naive() {
    let data = data();
    let evidence = with_world(&data);
    let e = evaluate(
        &evidence,
        &Target::identity(&data.machine),
        Likelihood::Exact,
    );
    let naive = score(&e, Estimator::Naive);
    for method in [Estimator::Model, Estimator::Dr, Estimator::Wdr] {
        let v = score(&e, method);
        assert!((v - naive).abs() < 1e-9 * naive, "{method}: {v} vs {naive}");
    }
}

#[test]
fn only_a_target_that_stretches_a_state_moves() {
    let data = data();
    let traces = Evidence::new(&data);
    let world = with_world(&data);
    let both = |target: &Target| {
        (
            evaluate(&traces, target, Likelihood::Exact),
            evaluate(&world, target, Likelihood::Exact),
        )
    };
    // Leaving exploration faster stretches nothing: the same estimates bit for bit.
    let faster = Target::new(&data.machine, &set("0.0.p=0.9")).unwrap();
    let (a, b) = both(&faster);
    for method in [Estimator::Model, Estimator::Dr, Estimator::Wdr] {
        assert_eq!(score(&a, method), score(&b, method), "{method}");
    }
    // Without phototaxis, exploration never ends: its chain joins the runs of exploration alone.
    let removal = Target::new(
        &data.machine,
        &Modification::RemoveState {
            state: 1,
            settings: Vec::new(),
        },
    )
    .unwrap();
    let (a, b) = both(&removal);
    let (ma, mb) = (score(&a, Estimator::Model), score(&b, Estimator::Model));
    assert_ne!(ma, mb);
    // Both say exploration alone forages about half as well as the canonical machine.
    let naive = score(&a, Estimator::Naive);
    for m in [ma, mb] {
        assert!(m > 0.3 * naive && m < 0.8 * naive, "{m} vs naive {naive}");
    }
}

#[test]
fn a_state_the_data_never_ran_is_estimated_from_its_alone_runs() {
    // Exploration never leaves (β 0 on black): the data never run phototaxis.
    let data = simulated(
        "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0 \
         --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12",
        3,
        70,
    );
    let target = Target::new(&data.machine, &set("0.0.p=0.54")).unwrap();
    let traces = evaluate(&Evidence::new(&data), &target, Likelihood::Exact);
    let why = traces.get(Estimator::Model).score.unwrap_err();
    assert!(why.to_string().contains("never executed"), "{why}");
    let world = evaluate(&with_world(&data), &target, Likelihood::Exact);
    let model = score(&world, Estimator::Model);
    assert!(model.is_finite() && model > 0.0, "{model}");
}
