//! End to end, on simulated swarms: per-robot reward detection against the simulator's own
//! count of each robot's deliveries, the identity property of every estimator, the model and
//! the doubly robust estimators on a removal whose truth is simulated, and bootstrap intervals.

use std::path::Path;

use pfsm_host::episode::{Dataset, DatasetBuilder};
use pfsm_host::estimate::world::{World, WorldSource};
use pfsm_host::estimate::{
    evaluate, intervals, Calibration, Estimator, Evidence, IntervalSettings, Likelihood,
    ModelResampling, Modification, Target,
};
use pfsm_shared::trace::{decode_all, Record};
use pfsm_shared::{parse, Machine};
use sim_hal::{run, Mission, RewardDetector, RunConfig};

const CANONICAL: &str = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 \
                         --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12";

fn data(machine: &Machine, config: &RunConfig, runs: u32, seed: u64) -> Dataset {
    let mut builder = DatasetBuilder::new();
    for r in 0..runs {
        let outcome = run(machine, config, r, seed + u64::from(r)).unwrap();
        builder
            .add_bytes(Path::new(&format!("run{r}.bin")), &outcome.dump())
            .unwrap();
    }
    builder.finish().unwrap()
}

#[test]
fn detected_deliveries_agree_with_the_simulators_count() {
    let machine = parse(CANONICAL).unwrap();
    let config = RunConfig::new(Mission::foraging());
    let detector = Mission::foraging().reward_detector();
    assert_eq!(detector, RewardDetector::Deliveries);
    let (mut matched, mut detected, mut delivered) = (0u64, 0u64, 0u64);
    for r in 0..6u32 {
        let outcome = run(&machine, &config, r, 500 + u64::from(r)).unwrap();
        let total: u32 = outcome.robots.iter().map(|x| x.deliveries).sum();
        assert_eq!(
            f64::from(total),
            outcome.score(),
            "deliveries sum to the score"
        );
        for (robot, trace) in outcome.traces.iter().enumerate() {
            let mut steps = Vec::new();
            decode_all(trace, |r| {
                if let Record::Step { step, .. } = r {
                    steps.push(step);
                }
            });
            assert_eq!(steps.len(), 1200);
            let d = detector.events(&steps).len() as u64;
            let t = u64::from(outcome.robots[robot].deliveries);
            matched += d.min(t);
            detected += d;
            delivered += t;
        }
    }
    let agreement = matched as f64 / detected.max(delivered) as f64;
    assert!(delivered > 100, "{delivered}");
    assert!(
        agreement >= 0.95,
        "agreement {agreement:.3}: {matched} matched, {detected} detected, {delivered} delivered"
    );
}

#[test]
fn the_behaviour_itself_is_estimated_as_naive_by_every_estimator() {
    let machine = parse(CANONICAL).unwrap();
    let mut mission = Mission::foraging();
    mission.robots = 10;
    mission.steps = 600;
    let d = data(&machine, &RunConfig::new(mission), 4, 70);
    let evidence = Evidence::new(&d);
    let naive = evidence.mean_score;
    let e = evaluate(&evidence, &Target::identity(&machine), Likelihood::Exact);
    assert!(e.support.is_ok());
    for s in &e.estimates {
        let value = s.score.unwrap_or_else(|why| panic!("{}: {why}", s.method));
        if s.method == Estimator::PwisPaper {
            // The paper's eq. 6 averages each state over its own visitors: not naive.
            assert!((value - naive).abs() > 1e-6, "{value} vs {naive}");
        } else {
            assert!(
                (value - naive).abs() <= 1e-9 * naive.abs().max(1.0),
                "{}: {value} vs naive {naive}",
                s.method
            );
        }
    }
}

#[test]
fn a_removal_is_estimated_near_its_simulated_truth_with_intervals() {
    // The canonical machine without phototaxis: exploring alone forages about half as well.
    let machine = parse(CANONICAL).unwrap();
    let config = RunConfig::new(Mission::foraging());
    let d = data(&machine, &config, 10, 0);
    let evidence = Evidence::new(&d);
    assert!(evidence
        .rewards
        .runs
        .iter()
        .all(|r| r.calibration == Calibration::Scaled));
    let rate = evidence.rewards.detection_rate().unwrap();
    assert!((0.9..=1.05).contains(&rate), "{rate}");

    let target = Target::new(
        &machine,
        &Modification::RemoveState {
            state: 1,
            settings: vec![],
        },
    )
    .unwrap();
    let truth_machine = target.machine.clone();
    let truth = (0..30u32)
        .map(|r| {
            run(&truth_machine, &config, r, 9000 + u64::from(r))
                .unwrap()
                .score()
        })
        .sum::<f64>()
        / 30.0;
    let e = evaluate(&evidence, &target, Likelihood::Exact);
    let naive = evidence.mean_score;
    for method in [Estimator::Model, Estimator::Dr, Estimator::Wdr] {
        let v = e.get(method).score.unwrap();
        assert!(
            (v - truth).abs() <= 0.25 * truth,
            "{method}: {v:.2} vs truth {truth:.2} (naive {naive:.2})"
        );
    }
    // With the world (exploration run alone stands in for the endless exploring): the same.
    let mut with_world = Evidence::new(&d);
    with_world.world = World::of(&d, WorldSource::Simulated).unwrap();
    let w = evaluate(&with_world, &target, Likelihood::Exact);
    for method in [Estimator::Model, Estimator::Dr, Estimator::Wdr] {
        let v = w.get(method).score.unwrap();
        assert!(
            (v - truth).abs() <= 0.25 * truth,
            "{method} with the world: {v:.2} vs truth {truth:.2} (naive {naive:.2})"
        );
        assert_ne!(v, e.get(method).score.unwrap(), "{method}");
    }
    // The paper's WIS cannot leave the range of the behaviour runs' scores.
    let wis = e.get(Estimator::Wis).score.unwrap();
    assert!((wis - truth).abs() > 0.5 * truth, "{wis} vs {truth}");

    let settings = IntervalSettings {
        resamples: 200,
        level: 0.95,
        seed: 3,
        ..Default::default()
    };
    let bounds = intervals(&evidence, &target, &e, &settings).unwrap();
    let again = intervals(&evidence, &target, &e, &settings).unwrap();
    assert_eq!(bounds, again, "seeded");
    for i in &bounds {
        let point = e.get(i.method).score;
        match (&i.interval, point) {
            (Ok(b), Ok(v)) => {
                assert!(b.percentile.lower <= b.percentile.upper);
                assert!(
                    (b.estimate - v).abs() <= 1e-6 * v.abs().max(1.0),
                    "{}",
                    i.method
                );
            }
            (Err(_), Err(_)) => {}
            (a, b) => panic!("{}: interval {a:?} for estimate {b:?}", i.method),
        }
    }
    let model = bounds
        .iter()
        .find(|i| i.method == Estimator::Model)
        .unwrap();
    let b = model.interval.as_ref().unwrap();
    assert!(b.percentile.lower < b.percentile.upper, "{b:?}");

    // The linearised bootstrap (the default, `b`) against refitting the model on every
    // resample: the same resamples, so the bounds differ only by the curvature the expansion
    // drops (measured here: the lower bound 21% of the width higher, the width 18% less).
    let refit = IntervalSettings {
        model: ModelResampling::Refit,
        ..settings
    };
    let exact = intervals(&evidence, &target, &e, &refit).unwrap();
    let exact = exact.iter().find(|i| i.method == Estimator::Model).unwrap();
    let r = exact.interval.as_ref().unwrap();
    assert!(
        (r.estimate - b.estimate).abs() <= 1e-6 * b.estimate.abs(),
        "{r:?}"
    );
    let width = r.percentile.upper - r.percentile.lower;
    for (linear, refitted) in [
        (b.percentile.lower, r.percentile.lower),
        (b.percentile.upper, r.percentile.upper),
    ] {
        assert!(
            (linear - refitted).abs() <= 0.3 * width,
            "linear {b:?} against refit {r:?}"
        );
    }
    let narrower = 1.0 - (b.percentile.upper - b.percentile.lower) / width;
    assert!(narrower.abs() <= 0.3, "linear {b:?} against refit {r:?}");
}

#[test]
fn a_single_run_has_estimates_but_no_interval() {
    let machine = parse(CANONICAL).unwrap();
    let mut mission = Mission::foraging();
    mission.robots = 6;
    mission.steps = 300;
    let d = data(&machine, &RunConfig::new(mission), 1, 5);
    let evidence = Evidence::new(&d);
    let target = Target::new(
        &machine,
        &Modification::RemoveState {
            state: 1,
            settings: vec![],
        },
    )
    .unwrap();
    let e = evaluate(&evidence, &target, Likelihood::Exact);
    for s in &e.estimates {
        if let Ok(v) = s.score {
            assert!(v.is_finite(), "{}", s.method);
        }
    }
    let err = intervals(&evidence, &target, &e, &IntervalSettings::default()).unwrap_err();
    assert!(err.to_string().contains("at least 2 groups"), "{err}");
}

/// A behaviour machine with a state its robots never reached (the condition into it, more than
/// ten neighbours with steepness 20, never fires among six robots): the model still follows the
/// behaviour for its reference, so the removal of that state gets a model estimate, and a
/// target that keeps the state is refused by name.
#[test]
fn a_state_the_robots_never_reached_leaves_the_other_targets_a_model_estimate() {
    let text = "--nstates 3 --s0 0 --rwm0 5 --n0 2 --n0x0 0 --c0x0 0 --p0x0 0.54 \
                --n0x1 1 --c0x1 3 --p0x1 10 --w0x1 20 \
                --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12 --s2 1 --n2 1 --n2x0 0 --c2x0 5 --p2x0 0.5";
    let machine = parse(text).unwrap();
    let mut mission = Mission::foraging();
    mission.robots = 6;
    mission.steps = 600;
    let d = data(&machine, &RunConfig::new(mission), 4, 11);
    let evidence = Evidence::new(&d);
    assert_eq!(evidence.observations.executed[2], 0, "state 2 was reached");
    let without = Target::new(
        &machine,
        &Modification::RemoveState {
            state: 2,
            settings: vec![],
        },
    )
    .unwrap();
    let e = evaluate(&evidence, &without, Likelihood::Exact);
    let model = e.get(Estimator::Model).score;
    let naive = evidence.mean_score;
    let v = model.unwrap_or_else(|why| panic!("no model estimate: {why}"));
    // Removing a state no robot entered leaves the swarm as it was.
    assert!(
        (v - naive).abs() <= 0.1 * naive.max(1.0),
        "{v} vs naive {naive}"
    );

    let without_phototaxis = Target::new(
        &machine,
        &Modification::RemoveState {
            state: 1,
            settings: vec![],
        },
    )
    .unwrap();
    let e = evaluate(&evidence, &without_phototaxis, Likelihood::Exact);
    let why = e.get(Estimator::Model).score.unwrap_err();
    assert!(why.to_string().contains("never"), "{why}");
}
