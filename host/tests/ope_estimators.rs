//! The estimators on small data sets whose answers are worked out by hand, and their
//! invariances.

use pfsm_host::ope::{
    bootstrap_estimate, ois, wis, EpisodeError, Episodes, Estimate, Evaluations, Policy, Start,
    Step, Undefined, WeightedReturn, Weighting,
};
use pfsm_host::stats::Bootstrap;

const TOLERANCE: f64 = 1e-12;

/// (state, b, π, reward) per step.
type Plain = [(u32, f64, f64, f64)];

fn episodes(data: &[&Plain]) -> Episodes {
    let mut episodes = Episodes::new();
    for steps in data {
        episodes
            .push_episode(
                steps
                    .iter()
                    .map(|&(s, b, pi, r)| Step::from_probabilities(s, 0, b, pi, r)),
            )
            .unwrap();
    }
    episodes
}

fn value(evaluations: &Evaluations, estimator: Weighting) -> f64 {
    match evaluations.get(estimator).estimate {
        Estimate::Value(v) => v,
        Estimate::Undefined { reason } => panic!("{estimator} undefined: {reason}"),
    }
}

fn assert_close(got: f64, want: f64, what: &str) {
    assert!(
        (got - want).abs() <= TOLERANCE * want.abs().max(1.0),
        "{what}: got {got}, want {want}"
    );
}

fn assert_values(evaluations: &Evaluations, want: [f64; 4]) {
    for (estimator, want) in Weighting::ALL.into_iter().zip(want) {
        assert_close(value(evaluations, estimator), want, estimator.name());
    }
}

/// Terminal rewards, equal lengths: W = (1, 3, 0), G = (3, 1, 5).
const TERMINAL: [&Plain; 3] = [
    &[(0, 0.5, 0.25, 0.0), (1, 0.5, 1.0, 3.0)],
    &[(0, 0.5, 0.75, 0.0), (2, 0.25, 0.5, 1.0)],
    &[(0, 0.5, 0.0, 0.0), (1, 0.5, 1.0, 5.0)],
];

/// Rewards at every step, lengths 2, 1, 3. Per-step ratios and cumulative weights:
/// episode 0: ρ = (2, ½), w = (2, 1), R = (1, 2);
/// episode 1: ρ = (½), w = (½), R = (4);
/// episode 2: ρ = (1, 3, ⅓), w = (1, 3, 1), R = (0, 1, 6); states (0, 1, 2).
const PER_STEP: [&Plain; 3] = [
    &[(0, 0.25, 0.5, 1.0), (1, 0.5, 0.25, 2.0)],
    &[(0, 0.5, 0.25, 4.0)],
    &[
        (0, 0.5, 0.5, 0.0),
        (1, 0.25, 0.75, 1.0),
        (2, 0.75, 0.25, 6.0),
    ],
];

#[test]
fn terminal_rewards_by_hand() {
    let e = episodes(&TERMINAL).evaluate(Start::Initial);
    // OIS = (1·3 + 3·1 + 0·5)/3 = 2, WIS = 6/4; with a terminal reward and equal lengths
    // PDIS = OIS and CWPDIS = WIS.
    assert_values(&e, [2.0, 1.5, 2.0, 1.5]);
    let d = e.wis.diagnostics;
    assert_eq!(d.episodes, 3);
    assert_eq!(d.nonzero, 2);
    assert_close(d.effective_sample_size, 16.0 / 10.0, "ESS");
    assert_close(d.max_weight_share.unwrap(), 0.75, "max share");
}

#[test]
fn per_step_rewards_by_hand() {
    let e = episodes(&PER_STEP).evaluate(Start::Initial);
    // W = (1, ½, 1), G = (3, 4, 7): OIS = 12/3, WIS = 12/2.5.
    // PDIS = (2·1 + 1·2 + ½·4 + 1·0 + 3·1 + 1·6)/3 = 15/3.
    // CWPDIS: t=0: (2 + 2 + 0)/(2 + ½ + 1) = 8/7; t=1: (2 + 3)/(1 + 3 + ½ ended) = 10/9;
    // t=2: 6/(1 + 1 ended + ½ ended) = 12/5.
    assert_values(&e, [4.0, 4.8, 5.0, 8.0 / 7.0 + 10.0 / 9.0 + 12.0 / 5.0]);
    let d = e.cwpdis.diagnostics;
    assert_eq!((d.episodes, d.nonzero), (3, 3));
    assert_close(d.effective_sample_size, 6.25 / 2.25, "ESS");
    assert_close(d.max_weight_share.unwrap(), 0.4, "max share");
}

#[test]
fn first_visit_values_by_hand() {
    let set = episodes(&PER_STEP);
    // State 1, visited by episodes 0 (from step 1) and 2 (from step 1):
    // episode 0: ρ = ½, R = (2); episode 2: ρ = (3, ⅓), w = (3, 1), R = (1, 6).
    // OIS = (½·2 + 1·7)/2 = 4, WIS = 8/1.5, PDIS = (1 + 3 + 6)/2 = 5,
    // CWPDIS = (1 + 3)/(½ + 3) + 6/(1 + ½ ended) = 8/7 + 4.
    let e = set.evaluate(Start::FirstVisit(1));
    assert_values(&e, [4.0, 16.0 / 3.0, 5.0, 8.0 / 7.0 + 4.0]);
    assert_eq!(e.ois.diagnostics.episodes, 2);
    // State 2: only episode 2, from its last step: W = ⅓, G = 6.
    assert_values(&set.evaluate(Start::FirstVisit(2)), [2.0, 6.0, 2.0, 6.0]);
    // A state nobody visits.
    let none = set.evaluate(Start::FirstVisit(9));
    for estimator in Weighting::ALL {
        assert_eq!(
            none.get(estimator).estimate,
            Estimate::Undefined {
                reason: Undefined::NoVisits
            }
        );
    }
    assert_eq!(none.wis.diagnostics.episodes, 0);
}

#[test]
fn permuting_episodes_changes_nothing() {
    let reference = episodes(&PER_STEP).evaluate(Start::Initial);
    for order in [[0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]] {
        let permuted = episodes(&order.map(|i| PER_STEP[i])).evaluate(Start::Initial);
        for estimator in Weighting::ALL {
            assert_close(
                value(&permuted, estimator),
                value(&reference, estimator),
                estimator.name(),
            );
        }
        assert_close(
            permuted.wis.diagnostics.effective_sample_size,
            reference.wis.diagnostics.effective_sample_size,
            "ESS",
        );
    }
}

#[test]
fn scaling_all_weights_leaves_wis_and_cwpdis_unchanged() {
    let reference = episodes(&PER_STEP).evaluate(Start::Initial);
    // Halving b at every first step doubles every cumulative weight.
    let scaled: Vec<Vec<(u32, f64, f64, f64)>> = PER_STEP
        .iter()
        .map(|steps| {
            let mut steps = steps.to_vec();
            steps[0].1 /= 2.0;
            steps
        })
        .collect();
    let scaled: Vec<&Plain> = scaled.iter().map(Vec::as_slice).collect();
    let scaled = episodes(&scaled).evaluate(Start::Initial);
    for estimator in [Weighting::Wis, Weighting::Cwpdis] {
        assert_close(
            value(&scaled, estimator),
            value(&reference, estimator),
            estimator.name(),
        );
    }
    for estimator in [Weighting::Ois, Weighting::Pdis] {
        assert_close(
            value(&scaled, estimator),
            2.0 * value(&reference, estimator),
            estimator.name(),
        );
    }
    assert_close(
        scaled.wis.diagnostics.effective_sample_size,
        reference.wis.diagnostics.effective_sample_size,
        "ESS",
    );
}

#[test]
fn target_equal_to_behaviour_gives_weight_one() {
    // Pseudo-random probabilities and rewards, π = b everywhere.
    let mut state = 12345u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut set = Episodes::new();
    let mut returns = Vec::new();
    for _ in 0..50 {
        let len = 1 + (next() * 30.0) as usize;
        let mut ret = 0.0;
        for t in 0..len {
            let b = 0.05 + 0.95 * next();
            let r = if next() < 0.3 {
                (next() * 10.0).round() - 3.0
            } else {
                0.0
            };
            ret += r;
            set.push(Step::from_probabilities(t as u32 % 5, 0, b, b, r))
                .unwrap();
        }
        set.end_episode().unwrap();
        returns.push(ret);
    }
    let mean = returns.iter().sum::<f64>() / returns.len() as f64;
    let e = set.evaluate(Start::Initial);
    // Every estimator is then the plain mean return.
    assert_values(&e, [mean; 4]);
    let d = e.wis.diagnostics;
    assert_eq!(d.nonzero, 50);
    assert_close(d.effective_sample_size, 50.0, "ESS");
    assert_close(d.max_weight_share.unwrap(), 1.0 / 50.0, "max share");
    for w in set.weighted_returns(Start::Initial) {
        assert_eq!(w.log_weight, 0.0);
    }
}

#[test]
fn zero_weights_and_no_episodes_are_undefined() {
    let zero = episodes(&[
        &[(0, 0.5, 0.0, 1.0)],
        &[(0, 0.5, 0.5, 0.0), (1, 0.3, 0.0, 2.0)],
    ]);
    let e = zero.evaluate(Start::Initial);
    for estimator in Weighting::ALL {
        assert_eq!(
            e.get(estimator).estimate,
            Estimate::Undefined {
                reason: Undefined::ZeroWeights
            },
            "{estimator}"
        );
        let d = e.get(estimator).diagnostics;
        assert_eq!((d.episodes, d.nonzero, d.max_weight_share), (2, 0, None));
        assert_eq!(d.effective_sample_size, 0.0);
    }
    let empty = Episodes::new().evaluate(Start::Initial);
    assert_eq!(
        empty.ois.estimate,
        Estimate::Undefined {
            reason: Undefined::NoEpisodes
        }
    );
    assert_eq!(
        wis(&[]).estimate,
        Estimate::Undefined {
            reason: Undefined::NoEpisodes
        }
    );
    let all_zero = [WeightedReturn {
        log_weight: f64::NEG_INFINITY,
        ret: 1.0,
    }];
    assert_eq!(
        ois(&all_zero).estimate,
        Estimate::Undefined {
            reason: Undefined::ZeroWeights
        }
    );
}

#[test]
fn behaviour_zero_with_target_positive_is_a_support_error() {
    let mut set = episodes(&TERMINAL);
    set.push(Step::from_probabilities(4, 0, 0.5, 0.5, 0.0))
        .unwrap();
    set.push(Step::from_probabilities(4, 1, 0.5, 0.5, 0.0))
        .unwrap();
    let error = set
        .push(Step::from_probabilities(5, 7, 0.0, 0.25, 0.0))
        .unwrap_err();
    assert_eq!(
        error,
        EpisodeError::Support {
            episode: 3,
            step: 2,
            state: 5,
            action: 7
        }
    );
    let message = error.to_string();
    assert!(message.contains("episode 3, step 2"), "{message}");
    // b = 0 and π = 0: an action neither takes, weight exactly 0 — not an error.
    set.push(Step::from_probabilities(5, 7, 0.0, 0.0, 1.0))
        .unwrap();
    set.end_episode().unwrap();
    let weights = set.weighted_returns(Start::Initial);
    assert_eq!(weights[3].log_weight, f64::NEG_INFINITY);
    // OIS = PDIS = (3 + 3 + 0 + 0)/4, WIS = 6/4; CWPDIS at step 1 counts the new episode's
    // weight so far (1): (3 + 3)/(1 + 3 + 0 + 1), and at step 2 adds 0/(…) = 0.
    assert_values(&set.evaluate(Start::Initial), [1.5, 1.5, 1.5, 1.2]);
}

#[test]
fn invalid_steps_are_rejected_and_leave_nothing_behind() {
    let mut set = episodes(&TERMINAL);
    let bad = Step {
        state: 0,
        action: 0,
        ln_b: 0.3,
        ln_pi: -1.0,
        reward: 0.0,
    };
    assert!(matches!(
        set.push(bad),
        Err(EpisodeError::Probability {
            episode: 3,
            step: 0,
            policy: Policy::Behaviour,
            ..
        })
    ));
    let nan = Step {
        state: 0,
        action: 0,
        ln_b: -1.0,
        ln_pi: f64::NAN,
        reward: 0.0,
    };
    assert!(matches!(
        set.push(nan),
        Err(EpisodeError::Probability {
            policy: Policy::Target,
            ..
        })
    ));
    let reward = Step::from_probabilities(0, 0, 0.5, 0.5, f64::INFINITY);
    assert!(matches!(set.push(reward), Err(EpisodeError::Reward { .. })));
    assert_eq!(set.end_episode(), Err(EpisodeError::Empty { episode: 3 }));
    // A whole episode with a bad step is dropped entirely.
    let steps = [
        Step::from_probabilities(0, 0, 0.5, 0.5, 1.0),
        Step::from_probabilities(0, 0, 0.0, 0.5, 1.0),
    ];
    assert!(set.push_episode(steps).is_err());
    assert_eq!((set.len(), set.steps()), (3, 6));
    assert_values(&set.evaluate(Start::Initial), [2.0, 1.5, 2.0, 1.5]);
}

#[test]
fn long_episodes_neither_underflow_nor_overflow() {
    // 1200 steps of ratio ½ (W = 2^-1200) or 2 (W = 2^1200): far outside f64 as products.
    for (b, pi) in [(0.5, 0.25), (0.25, 0.5)] {
        let mut set = Episodes::new();
        for (scale, ret) in [(1.0, 2.0), (0.5, 5.0)] {
            for t in 0..1200 {
                let pi = if t == 0 { pi * scale } else { pi };
                let r = if t == 1199 { ret } else { 0.0 };
                set.push(Step::from_probabilities(0, 0, b, pi, r)).unwrap();
            }
            set.end_episode().unwrap();
        }
        let e = set.evaluate(Start::Initial);
        // Weights W and W/2: WIS = (2 + 5/2)/1.5 = 3, whatever W is.
        assert_close(value(&e, Weighting::Wis), 3.0, "WIS");
        assert_close(value(&e, Weighting::Cwpdis), 3.0, "CWPDIS");
        assert_close(e.wis.diagnostics.effective_sample_size, 2.25 / 1.25, "ESS");
        let ois = e.ois.estimate;
        if pi > b {
            assert_eq!(
                ois,
                Estimate::Undefined {
                    reason: Undefined::Overflow
                }
            );
        } else {
            assert_eq!(ois, Estimate::Value(0.0), "2^-1200 · 2.25 underflows to 0");
        }
    }
}

#[test]
fn summed_weights_give_the_same_ois_and_wis() {
    let set = episodes(&PER_STEP);
    let weights = set.weighted_returns(Start::Initial);
    let e = set.evaluate(Start::Initial);
    assert_eq!(ois(&weights).estimate, e.ois.estimate);
    assert_eq!(wis(&weights).estimate, e.wis.estimate);
    assert_eq!(wis(&weights).diagnostics, e.wis.diagnostics);
    let nan = [WeightedReturn {
        log_weight: f64::NAN,
        ret: 1.0,
    }];
    assert_eq!(
        wis(&nan).estimate,
        Estimate::Undefined {
            reason: Undefined::InvalidInput
        }
    );
}

#[test]
fn selections_repeat_and_skip_episodes() {
    let set = episodes(&TERMINAL);
    let once = set.evaluate_selection(&[0, 1], Start::Initial);
    let twice = set.evaluate_selection(&[0, 1, 1, 0], Start::Initial);
    // W = (1, 3), G = (3, 1): WIS = 6/4 either way; OIS = 6/2.
    assert_close(value(&once, Weighting::Wis), 1.5, "WIS");
    assert_close(value(&twice, Weighting::Wis), 1.5, "WIS");
    assert_close(value(&twice, Weighting::Ois), 3.0, "OIS");
    assert_eq!(twice.ois.diagnostics.episodes, 4);
}

#[test]
fn bootstrap_over_runs() {
    // Four runs of two episodes; run 3's episodes have weight 0.
    let mut data: Vec<&Plain> = Vec::new();
    let runs: [[&Plain; 2]; 4] = [
        [&[(0, 0.5, 0.5, 1.0)], &[(0, 0.5, 0.25, 3.0)]],
        [&[(0, 0.5, 0.5, 2.0)], &[(0, 0.5, 1.0, 0.0)]],
        [&[(0, 0.5, 0.75, 4.0)], &[(0, 0.5, 0.5, 1.0)]],
        [&[(0, 0.5, 0.0, 9.0)], &[(0, 0.5, 0.0, 9.0)]],
    ];
    for run in &runs {
        data.extend(run);
    }
    let set = episodes(&data);
    let groups: Vec<Vec<usize>> = (0..4).map(|r| vec![2 * r, 2 * r + 1]).collect();
    let config = Bootstrap {
        resamples: 2000,
        level: 0.9,
        seed: 3,
    };
    let b = bootstrap_estimate(&set, &groups, Start::Initial, Weighting::Wis, &config).unwrap();
    let again = bootstrap_estimate(&set, &groups, Start::Initial, Weighting::Wis, &config).unwrap();
    assert_eq!(b, again, "same seed, same intervals");
    assert_close(
        b.estimate,
        value(&set.evaluate(Start::Initial), Weighting::Wis),
        "estimate",
    );
    assert!(b.percentile.lower <= b.estimate && b.estimate <= b.percentile.upper);
    // A resample of only run 3 (probability (1/4)^4) has no support and is left out.
    assert!(
        b.defined <= b.resamples && b.defined > 1900,
        "{}",
        b.defined
    );
    let bca = b.bca.expect("BCa defined");
    assert!(bca.lower < bca.upper);
}
