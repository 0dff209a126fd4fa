//! The condensed evidence (counts of distinct keys between first visits and episode ends) gives
//! the same estimates as the generic OPE core fed step by step with each step's probabilities.
//! Episodes of different lengths make CWPDIS differ from WIS, so the interval alignment is tested.

#[path = "estimate_common/mod.rs"]
mod common;

use common::*;
use pfsm_host::estimate::{
    estimate, Estimator, Evidence, Likelihood, Modification, Setting, Target,
};
use pfsm_host::ope::{self, Estimate, Start};
use pfsm_shared::trace::Step;
use pfsm_shared::{Action, Ground, Machine, Observation, TransitionDistribution};

/// A small deterministic generator (SplitMix64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Steps sampled from `machine` with random observations.
fn sample(machine: &Machine, rng: &mut Rng, len: usize) -> Vec<Step> {
    let observe = |rng: &mut Rng| Observation {
        ground: [Ground::Black, Ground::Gray, Ground::White][(rng.next() % 3) as usize],
        neighbours: (rng.next() % 8) as u8,
    };
    follow(machine, len, rng, observe, Rng::uniform)
}

fn action(step: &Step) -> Action {
    step.fired.map_or(Action::Stay, Action::Take)
}

/// ln π and ln b of one step, computed directly from the two machines' distributions.
fn ln_step(
    behaviour: &Machine,
    target: &Target,
    likelihood: Likelihood,
    step: &Step,
) -> (f64, f64) {
    let a = action(step);
    let b_state = &behaviour.states()[step.state as usize];
    let pi_state = target
        .state_of(step.state)
        .map(|s| &target.machine.states()[s as usize]);
    let pi_action = target.action_of(step.state, a);
    match likelihood {
        Likelihood::Exact => {
            let b = TransitionDistribution::of_state(b_state, step.observation, step.entering)
                .probability(a);
            let pi = match (pi_state, pi_action) {
                (Some(s), Some(ta)) => {
                    TransitionDistribution::of_state(s, step.observation, step.entering)
                        .probability(ta)
                }
                _ => 0.0,
            };
            (pi.ln(), b.ln())
        }
        Likelihood::Analyzer => {
            let q = |s: &pfsm_shared::State, k: u8| {
                pfsm_shared::firing_probability(
                    &s.transitions[k as usize].condition,
                    step.observation,
                ) / s.transitions.len() as f64
            };
            let Some(s) = pi_state else {
                return (f64::NEG_INFINITY, 0.0);
            };
            match (a, pi_action) {
                (Action::Stay, _) => (0.0, 0.0),
                (Action::Take(k), Some(Action::Take(tk))) => (q(s, tk).ln(), q(b_state, k).ln()),
                (Action::Take(k), _) => (f64::NEG_INFINITY, q(b_state, k).ln()),
            }
        }
    }
}

/// Asserts both are the same number (or both undefined); true if a number was compared.
fn close_estimate(
    a: Result<f64, impl std::fmt::Debug>,
    b: Estimate,
    scale: f64,
    what: &str,
) -> bool {
    match (a, b) {
        (Ok(x), Estimate::Value(y)) => {
            assert!(
                (x - y * scale).abs() <= 1e-9 * (1.0 + x.abs()),
                "{what}: {x} vs {}",
                y * scale
            );
            true
        }
        (Err(_), Estimate::Undefined { .. }) => false,
        (x, y) => panic!("{what}: {x:?} vs {y:?}"),
    }
}

#[test]
fn condensed_estimates_equal_step_by_step_estimates() {
    let m = machine(FOUR_STATES);
    let mut rng = Rng(42);
    // Runs of different lengths, 4 robots each.
    let mut dumps = Vec::new();
    for (run, len) in [(1u32, 60usize), (2, 90), (3, 90), (4, 140)] {
        let robots: Vec<Vec<Step>> = (0..4).map(|_| sample(&m, &mut rng, len)).collect();
        dumps.push((
            format!("{run}.bin"),
            dump(&m, run, f64::from(run) * 1.5, &robots),
        ));
    }
    let data = dataset(dumps);
    let evidence = Evidence::new(&data);
    let scale = data.mean_robots();

    let mut modifications: Vec<Modification> = (0..4)
        .map(|state| Modification::RemoveState {
            state,
            settings: vec![],
        })
        .collect();
    for s in ["0.0.p=0.2", "0.1.w=3", "1.1.p=0.9", "3.1.p=2"] {
        modifications.push(Modification::Set(vec![s.parse::<Setting>().unwrap()]));
    }
    let mut compared = 0;
    let mut numbers = 0;
    for modification in &modifications {
        let target = Target::new(&m, modification).unwrap();
        for likelihood in [Likelihood::Exact, Likelihood::Analyzer] {
            let Ok(e) = estimate(&evidence, &target, likelihood) else {
                continue;
            };
            let mut episodes = ope::Episodes::new();
            for episode in &data.episodes {
                let last = episode.steps.len() - 1;
                let steps = episode.steps.iter().enumerate().map(|(t, step)| {
                    let (ln_pi, ln_b) = ln_step(&m, &target, likelihood, step);
                    ope::Step {
                        state: u32::from(step.state),
                        action: 0,
                        ln_b,
                        ln_pi,
                        reward: if t == last { episode.reward() } else { 0.0 },
                    }
                });
                episodes.push_episode(steps).unwrap();
            }
            let whole = episodes.evaluate(Start::Initial);
            let what = format!("{modification:?} {likelihood}");
            let episode_methods = [
                (Estimator::EpisodeOis, &whole.ois),
                (Estimator::EpisodeWis, &whole.wis),
                (Estimator::EpisodePdis, &whole.pdis),
                (Estimator::EpisodeCwpdis, &whole.cwpdis),
            ];
            for (method, evaluation) in episode_methods {
                let close = close_estimate(e.get(method).score, evaluation.estimate, scale, &what);
                // Defined estimates are counted once per case, by the first method.
                if method == Estimator::EpisodeOis {
                    numbers += usize::from(close);
                }
            }
            // First-visit values per target state.
            for s in &e.states {
                let visit = episodes.evaluate(Start::FirstVisit(u32::from(s.behaviour_state)));
                let ok = |e: Estimate| match e {
                    Estimate::Value(v) => Ok(v),
                    Estimate::Undefined { reason } => Err(reason),
                };
                numbers += usize::from(close_estimate(
                    ok(s.wis.estimate),
                    visit.wis.estimate,
                    1.0,
                    &what,
                ));
                close_estimate(ok(s.ois.estimate), visit.ois.estimate, 1.0, &what);
                assert_eq!(s.episodes, visit.wis.diagnostics.episodes);
            }
            compared += 1;
        }
    }
    assert!(compared >= 12, "{compared}");
    assert!(numbers >= 30, "{numbers}");
    // The lengths differ, so CWPDIS is not WIS for at least one target.
    let t = Target::new(&m, &modifications[4]).unwrap();
    let e = estimate(&evidence, &t, Likelihood::Exact).unwrap();
    let (w, c) = (
        e.get(Estimator::EpisodeWis).score.unwrap(),
        e.get(Estimator::EpisodeCwpdis).score.unwrap(),
    );
    assert!((w - c).abs() > 1e-6, "{w} {c}");
}
