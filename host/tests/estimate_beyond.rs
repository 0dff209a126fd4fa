//! The model and the doubly robust estimator on synthetic worlds whose probabilities are known,
//! so that their expectations can be enumerated.

use pfsm_host::episode::{Dataset, Episode};
use pfsm_host::estimate::model::{ObservationModel, Plan, Resolution};
use pfsm_host::estimate::{ControlVariates, Evidence, Likelihood, Modification, Setting, Target};
use pfsm_shared::trace::{RunRecord, Step};
use pfsm_shared::{parse, Action, Ground, Machine, Observation, TransitionDistribution};

/// Exploration → phototaxis on black (β 0.5); phototaxis → exploration on white (β 0.3).
const MACHINE: &str = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.5 \
                       --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.3";
/// The world: every step's floor is drawn anew, black with this probability (by the state the
/// robot is in: exploring finds sources, phototaxis heads for the nest), else white.
const BLACK: [f64; 2] = [0.4, 0.1];
const STEPS: usize = 5;

/// One trajectory: its steps and its probability under a machine.
fn trajectories(machine: &Machine) -> Vec<(Vec<Step>, f64)> {
    fn grow(
        machine: &Machine,
        steps: &mut Vec<Step>,
        p: f64,
        state: u8,
        entering: bool,
        out: &mut Vec<(Vec<Step>, f64)>,
    ) {
        if steps.len() == STEPS {
            out.push((steps.clone(), p));
            return;
        }
        let black = BLACK[state as usize];
        for (ground, pg) in [(Ground::Black, black), (Ground::White, 1.0 - black)] {
            let observation = Observation {
                ground,
                neighbours: 0,
            };
            let d = TransitionDistribution::of_state(
                &machine.states()[state as usize],
                observation,
                entering,
            );
            let actions = std::iter::once(Action::Stay).chain((0..d.len as u8).map(Action::Take));
            for action in actions {
                let pa = d.probability(action);
                if pa == 0.0 {
                    continue;
                }
                let fired = match action {
                    Action::Stay => None,
                    Action::Take(k) => Some(k),
                };
                steps.push(Step {
                    state,
                    entering,
                    observation,
                    fired,
                });
                let (next, enter) = match fired {
                    Some(k) => (
                        machine.states()[state as usize].transitions[k as usize].destination,
                        true,
                    ),
                    None => (state, false),
                };
                grow(machine, steps, p * pg * pa, next, enter, out);
                steps.pop();
            }
        }
    }
    let mut out = Vec::new();
    grow(machine, &mut Vec::new(), 1.0, 0, true, &mut out);
    out
}

/// Deliveries (a black floor, later a white one) in `steps`.
fn deliveries(steps: &[Step]) -> f64 {
    sim_hal::RewardDetector::Deliveries.events(steps).len() as f64
}

/// A data set of these episodes, one robot per run, each run scoring its own deliveries.
fn dataset(machine: &Machine, episodes: &[Vec<Step>]) -> Dataset {
    Dataset {
        machine: machine.clone(),
        episodes: episodes
            .iter()
            .enumerate()
            .map(|(r, steps)| Episode {
                run: r as u32,
                robot: 0,
                score: deliveries(steps),
                robots: 1,
                steps: steps.clone(),
            })
            .collect(),
        runs: episodes
            .iter()
            .enumerate()
            .map(|(r, steps)| RunRecord {
                run: r as u32,
                score: deliveries(steps),
                robots: 1,
                steps: STEPS as u32,
            })
            .collect(),
        excluded: Vec::new(),
        dumps: Vec::new(),
        destination_firings: false,
        mission: pfsm_host::episode::unrecorded_mission(),
    }
}

fn target(machine: &Machine) -> Target {
    let setting: Setting = "0.0.p=0.8".parse().unwrap();
    Target::new(machine, &Modification::Set(vec![setting])).unwrap()
}

/// A model fitted on some data, as DR's control variates (any model will do for unbiasedness).
fn fitted_model(machine: &Machine) -> ObservationModel {
    let some: Vec<Vec<Step>> = trajectories(machine)
        .into_iter()
        .step_by(7)
        .map(|(s, _)| s)
        .collect();
    let evidence = Evidence::new(&dataset(machine, &some));
    let runs: Vec<usize> = (0..some.len()).collect();
    evidence
        .observations
        .fit(&runs, Resolution::for_machines(machine, machine))
}

#[test]
fn doubly_robust_is_unbiased_by_enumeration() {
    let machine = parse(MACHINE).unwrap();
    let t = target(&machine);
    // The truth: the target's expected deliveries, enumerated.
    let truth: f64 = trajectories(&t.machine)
        .iter()
        .map(|(steps, p)| p * deliveries(steps))
        .sum();
    let behaviour = trajectories(&machine);
    let total: f64 = behaviour.iter().map(|(_, p)| p).sum();
    assert!((total - 1.0).abs() < 1e-12, "{total}");

    let model = fitted_model(&machine);
    let executed = [1, 1];
    let plan = Plan::new(&t, &model, &executed).unwrap();
    let values = model.values(&plan, STEPS, true);
    let control = ControlVariates {
        model: &model,
        plan: &plan,
        values: &values,
        machine: &t.machine,
        scale: 1.0,
    };
    let (mut dr, mut pdis, mut plain) = (0.0, 0.0, 0.0);
    for (steps, p) in &behaviour {
        let evidence = Evidence::new(&dataset(&machine, std::slice::from_ref(steps)));
        let target = target(&machine);
        let ratios = evidence.key_probabilities(&target, Likelihood::Exact);
        let sums = evidence
            .decisions
            .sums(&target, ratios.log_ratios(), Some(&control));
        let e = sums.estimates(&[0]);
        dr += p * e.dr.unwrap();
        pdis += p * e.pdis.unwrap();
        plain += p * deliveries(steps);
    }
    assert!((dr - truth).abs() < 1e-12, "E[DR] {dr} vs truth {truth}");
    assert!(
        (pdis - truth).abs() < 1e-12,
        "E[PDIS] {pdis} vs truth {truth}"
    );
    // The change matters: the behaviour's own expectation is another number.
    assert!((plain - truth).abs() > 1e-3, "{plain} vs {truth}");
}

#[test]
fn the_model_propagates_its_chain_exactly() {
    // Brute force: enumerate every path of the model's own chain and the target's transition
    // probabilities, and compare with its backward induction.
    let machine = parse(MACHINE).unwrap();
    let model = fitted_model(&machine);
    for t in [Target::identity(&machine), target(&machine)] {
        let plan = Plan::new(&t, &model, &[1, 1]).unwrap();
        let horizon = 6;
        let values = model.values(&plan, horizon, true);
        for ground in [Ground::Black, Ground::White] {
            let o = Resolution::for_machines(&machine, &t.machine).index(Observation {
                ground,
                neighbours: 0,
            });
            let memory = sim_hal::RewardDetector::Deliveries.initial(ground);
            let x = (0, true, o, plan.context(0, memory));
            let brute = enumerate(&model, &plan, x, horizon - 1);
            let backward = values.at(horizon).get(plan.index(x.0, x.1, x.2, x.3));
            assert!(
                (brute - backward).abs() < 1e-12,
                "{ground:?}: brute {brute} vs backward {backward}"
            );
        }
    }
}

/// Expected reward of `moves` more steps from x = (state, entering, observation, context).
fn enumerate(
    model: &ObservationModel,
    plan: &Plan,
    x: (usize, bool, usize, usize),
    moves: usize,
) -> f64 {
    if moves == 0 {
        return 0.0;
    }
    let (j, entering, o, c) = x;
    let (stay, takes) = plan.actions(j, o);
    let choices: Vec<(f64, usize, bool)> = if entering {
        vec![(1.0, j, false)]
    } else {
        std::iter::once((stay, j, false))
            .chain(takes.iter().map(|&(p, d)| (p, d, true)))
            .collect()
    };
    let mut sum = 0.0;
    for (pa, next, enter) in choices {
        for (o2, c2, p, r) in model.successors_of(plan.behaviour_state(j), o, c) {
            sum += pa * p * (r + enumerate(model, plan, (next, enter, o2, c2), moves - 1));
        }
    }
    sum
}
