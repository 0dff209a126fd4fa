//! The exact transition distribution against brute force over orders and against sampling.

use pfsm_shared::{
    firing_probability, parse, Action, Condition, Ground, Observation, TransitionDistribution,
};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

/// P(take k) by averaging over all K! orders, the definition itself.
fn brute_force(q: &[f64]) -> (f64, Vec<f64>) {
    let k = q.len();
    let mut orders = Vec::new();
    permutations(&mut (0..k).collect::<Vec<_>>(), 0, &mut orders);
    let mut take = vec![0.0; k];
    for order in &orders {
        let mut none_before = 1.0;
        for &t in order {
            take[t] += none_before * q[t] / orders.len() as f64;
            none_before *= 1.0 - q[t];
        }
    }
    (q.iter().map(|x| 1.0 - x).product(), take)
}

fn permutations(items: &mut Vec<usize>, start: usize, out: &mut Vec<Vec<usize>>) {
    if start == items.len() {
        out.push(items.clone());
        return;
    }
    for i in start..items.len() {
        items.swap(start, i);
        permutations(items, start + 1, out);
        items.swap(start, i);
    }
}

#[test]
fn exact_distribution_matches_enumeration_over_orders() {
    let mut rng = Pcg64::seed_from_u64(7);
    for case in 0..5000 {
        let k = 1 + case % 4;
        let q: Vec<f64> = (0..k)
            .map(|_| match rng.random_range(0..5) {
                0 => 0.0,
                1 => 1.0,
                _ => rng.random::<f64>(),
            })
            .collect();
        let d = TransitionDistribution::from_firing(&q);
        let (stay, take) = brute_force(&q);
        assert!((d.stay - stay).abs() < 1e-12, "{q:?}");
        assert_eq!(d.takes().len(), k);
        for (exact, brute) in d.takes().iter().zip(&take) {
            assert!((exact - brute).abs() < 1e-12, "{q:?}: {exact} vs {brute}");
        }
        let total: f64 = d.stay + d.takes().iter().sum::<f64>();
        assert!((total - 1.0).abs() < 1e-12, "{q:?} sums to {total}");
    }
}

#[test]
fn exact_distribution_matches_the_sampling_procedure() {
    // AutoMoDe's procedure: shuffle, try each in order, first success wins.
    let mut rng = Pcg64::seed_from_u64(11);
    for q in [
        vec![0.3],
        vec![0.5, 0.5],
        vec![0.9, 0.1, 0.4],
        vec![0.2, 0.7, 0.05, 1.0],
        vec![0.0, 0.6, 0.6, 0.3],
    ] {
        let n = 200_000;
        let mut counts = vec![0usize; q.len() + 1];
        let mut order: Vec<usize> = (0..q.len()).collect();
        for _ in 0..n {
            for i in (1..order.len()).rev() {
                order.swap(i, rng.random_range(0..=i));
            }
            let fired = order.iter().copied().find(|&t| rng.random::<f64>() < q[t]);
            counts[fired.map_or(q.len(), |t| t)] += 1;
        }
        let d = TransitionDistribution::from_firing(&q);
        let mut expected: Vec<f64> = d.takes().to_vec();
        expected.push(d.stay);
        for (c, p) in counts.iter().zip(&expected) {
            let se = (p * (1.0 - p) / n as f64).sqrt().max(1e-9);
            let f = *c as f64 / n as f64;
            assert!(
                (f - p).abs() <= 4.0 * se,
                "{q:?}: observed {f}, exact {p}, se {se}"
            );
        }
    }
}

#[test]
fn entering_steps_never_transition() {
    let m = parse("--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 5 --p0x0 1 --s1 2 --n1 1 --n1x0 0 --c1x0 5 --p1x0 1").unwrap();
    let obs = Observation {
        ground: Ground::Gray,
        neighbours: 0,
    };
    let entering = TransitionDistribution::of_state(&m.states()[0], obs, true);
    assert_eq!(entering.probability(Action::Stay), 1.0);
    assert_eq!(entering.probability(Action::Take(0)), 0.0);
    let running = TransitionDistribution::of_state(&m.states()[0], obs, false);
    assert_eq!(running.probability(Action::Take(0)), 1.0);
    assert_eq!(running.probability(Action::Take(3)), 0.0);
}

#[test]
fn firing_probabilities_follow_the_condition_table() {
    let obs = |ground, neighbours| Observation { ground, neighbours };
    let black = Condition::BlackFloor { beta: 0.4 };
    assert_eq!(firing_probability(&black, obs(Ground::Black, 0)), 0.4);
    assert_eq!(firing_probability(&black, obs(Ground::Gray, 0)), 0.0);
    let gray = Condition::GrayFloor { beta: 0.3 };
    assert_eq!(firing_probability(&gray, obs(Ground::Gray, 3)), 0.3);
    assert_eq!(firing_probability(&gray, obs(Ground::White, 3)), 0.0);
    let white = Condition::WhiteFloor { beta: 0.2 };
    assert_eq!(firing_probability(&white, obs(Ground::White, 3)), 0.2);
    // ξ = 3.7 acts as 3: at n = 3 the logistic is exactly ½.
    let n = Condition::NeighborsCount { xi: 3.7, eta: 2.0 };
    assert!((firing_probability(&n, obs(Ground::Gray, 3)) - 0.5).abs() < 1e-15);
    let expected = 1.0 / (1.0 + (2.0f64 * (3.0 - 5.0)).exp());
    assert!((firing_probability(&n, obs(Ground::Gray, 5)) - expected).abs() < 1e-15);
    let inv = Condition::InvertedNeighborsCount { xi: 3.0, eta: 2.0 };
    assert!((firing_probability(&inv, obs(Ground::Gray, 5)) - (1.0 - expected)).abs() < 1e-15);
    assert_eq!(
        firing_probability(
            &Condition::FixedProbability { beta: 0.7 },
            obs(Ground::Black, 9)
        ),
        0.7
    );
    // Ground classes from the reference model's values and AutoMoDe's thresholds.
    assert_eq!(Ground::from_value(0.0), Ground::Black);
    assert_eq!(Ground::from_value(0.1), Ground::Black);
    assert_eq!(Ground::from_value(0.5), Ground::Gray);
    assert_eq!(Ground::from_value(0.95), Ground::White);
    assert_eq!(Ground::from_value(1.0), Ground::White);
}

#[test]
fn inversion_picks_each_action_over_its_share_of_the_unit_interval() {
    let d = TransitionDistribution::from_firing(&[0.5, 0.25, 0.1]);
    let (t0, t1) = (d.takes()[0], d.takes()[1]);
    assert_eq!(d.action_at(0.0), Action::Take(0));
    assert_eq!(d.action_at(t0 * 0.999), Action::Take(0));
    assert_eq!(d.action_at(t0 * 1.001), Action::Take(1));
    assert_eq!(d.action_at(t0 + t1 * 1.001), Action::Take(2));
    assert_eq!(
        d.action_at(1.0 - d.probability(Action::Stay) * 0.999),
        Action::Stay
    );
    assert_eq!(d.action_at(0.999_999), Action::Stay);
    // Over a fine grid of u, each action gets its probability's share.
    let n = 100_000;
    for action in [
        Action::Take(0),
        Action::Take(1),
        Action::Take(2),
        Action::Stay,
    ] {
        let share = (0..n)
            .filter(|i| d.action_at((*i as f64 + 0.5) / n as f64) == action)
            .count() as f64
            / n as f64;
        assert!(
            (share - d.probability(action)).abs() < 2.0 / n as f64,
            "{action:?}"
        );
    }
}
