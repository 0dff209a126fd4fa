//! The paper's estimators and the whole-episode ones on hand-worked data sets with exact answers.

#[path = "estimate_common/mod.rs"]
mod common;

use common::*;
use pfsm_host::estimate::{
    behaviour_values, estimate, Estimator, Evidence, Likelihood, Modification, NoEstimate, Setting,
    Target,
};
use pfsm_host::ope::{Estimate, Undefined};
use pfsm_shared::{Action, Ground, Param, ParamSite};

fn set(text: &str) -> Modification {
    Modification::Set(vec![text.parse::<Setting>().unwrap()])
}

fn score(e: &pfsm_host::estimate::Estimation, method: Estimator) -> f64 {
    match e.get(method).score {
        Ok(v) => v,
        Err(why) => panic!("{method}: {why}"),
    }
}

#[test]
fn behaviour_values_follow_algorithm_1() {
    let evidence = Evidence::new(&hand_dataset());
    let v = behaviour_values(&evidence);
    // G_T: run 1 → 2, run 2 → 1. S0 visited by all four, S1 by A and C.
    assert_eq!(v[0].episodes, 4);
    assert_eq!(v[1].episodes, 2);
    assert_eq!(v[0].value, Some(1.5));
    assert_eq!(v[1].value, Some(1.5));
    // GP = G_T k_s / T: S0 → 1, 2, 1/2, 1; S1 → 1, 1/2.
    assert_eq!(v[0].proportional, Some(9.0 / 8.0));
    assert_eq!(v[1].proportional, Some(0.75));
    assert_eq!(v[0].time_share, 12.0 / 16.0);
    assert_eq!(v[0].fired, vec![2]);
    assert_eq!(v[1].fired, vec![1]);
    // Visits: S0 the four starts and S1's one return, S1 the two firings of 0.0; 12 and 4 steps.
    assert_eq!((v[0].visits, v[0].steps), (5, 12));
    assert_eq!((v[1].visits, v[1].steps), (2, 4));
    assert_eq!(v[0].mean_visit(), Some(2.4));
    assert_eq!(v[1].mean_visit(), Some(2.0));
}

#[test]
fn parameter_change_gives_the_hand_computed_estimates() {
    let data = hand_dataset();
    let evidence = Evidence::new(&data);
    // β of 0.0 from 0.5 to 0.25: fire on black ×1/2, stay on black ×3/2, other steps ×1.
    // Weights A 1/2, B 9/4, C 1/2, D 3/2; from S1's first visit, A and C weigh 1.
    let target = Target::new(&data.machine, &set("0.0.p=0.25")).unwrap();
    let e = estimate(&evidence, &target, Likelihood::Exact).unwrap();
    assert_eq!(e.episodes, 4);
    assert!(close(score(&e, Estimator::Naive), 3.0));
    // v_t(0) = 7.5 / 4.75 = 30/19, v_t(1) = 3/2, V_b = 3/2 both, Ḡ_T = 3/2, n = 2.
    assert!(close(score(&e, Estimator::Wis), 117.0 / 38.0));
    // OIS: v(0) = 7.5 / 4 = 15/8.
    assert!(close(score(&e, Estimator::Ois), 27.0 / 8.0));
    // The paper's PWIS: 27/19 + 3/4, times n.
    assert!(close(score(&e, Estimator::PwisPaper), 165.0 / 38.0));
    // PWIS normalised over every episode: S1's visitors A and C (weight 1, GP 3/4 each) over
    // A, C and the non-visitors B (9/4) and D (3/2): 27/19 + 1.5/5.75, times n.
    assert!(close(score(&e, Estimator::Pwis), 1470.0 / 437.0));
    assert!(close(score(&e, Estimator::EpisodeOis), 15.0 / 4.0));
    assert!(close(score(&e, Estimator::EpisodeWis), 60.0 / 19.0));
    // Terminal reward, equal lengths: PDIS = OIS, CWPDIS = WIS.
    assert!(close(score(&e, Estimator::EpisodePdis), 15.0 / 4.0));
    assert!(close(score(&e, Estimator::EpisodeCwpdis), 60.0 / 19.0));
    let d = e.get(Estimator::EpisodeWis).diagnostics.unwrap();
    assert!(close(d.effective_sample_size, 361.0 / 125.0));
    assert_eq!(d.nonzero, 4);
    assert!(close(d.max_weight_share.unwrap(), 9.0 / 19.0));
    // The per-state diagnostics name the state with the fewest effective episodes.
    assert_eq!(e.get(Estimator::Wis).weakest_state, Some(1));
    let s0 = e.states.iter().find(|s| s.state == 0).unwrap();
    assert_eq!(s0.wis.estimate, Estimate::Value(30.0 / 19.0));
}

#[test]
fn analyzer_likelihood_counts_only_fired_steps() {
    let data = hand_dataset();
    let evidence = Evidence::new(&data);
    let target = Target::new(&data.machine, &set("0.0.p=0.25")).unwrap();
    let e = estimate(&evidence, &target, Likelihood::Analyzer).unwrap();
    // Fires on black weigh (0.25/1)/(0.5/1) = 1/2; stays are ignored: A 1/2, B 1, C 1/2, D 1.
    // Episode WIS = (1 + 2 + 1/2 + 1) / 3 = 3/2 per robot.
    assert!(close(score(&e, Estimator::EpisodeWis), 3.0));
    assert!(close(score(&e, Estimator::EpisodeOis), 2.0 * 4.5 / 4.0));
    // Exact gives 60/19 for the same change.
    let exact = estimate(&evidence, &target, Likelihood::Exact).unwrap();
    assert!(score(&exact, Estimator::EpisodeWis) > 3.1);
}

#[test]
fn analyzer_divides_by_the_number_of_transitions_of_each_machine() {
    use Ground::*;
    // S0 has two transitions (to S1 on black β=0.5, to S2 fixed β=0.1); removing S2 leaves one.
    let text = "--nstates 3 --s0 0 --rwm0 5 --n0 2 --n0x0 0 --c0x0 0 --p0x0 0.5 \
                --n0x1 1 --c0x1 5 --p0x1 0.1 --s1 1 --s2 1";
    let m = machine(text);
    let a = floor(&m, &[(White, None), (Black, Some(0)), (Gray, None)]);
    let b = floor(&m, &[(White, None), (White, None), (White, None)]);
    let data = dataset(vec![("r.bin".into(), dump(&m, 1, 2.0, &[a, b]))]);
    let evidence = Evidence::new(&data);
    let target = removal(&m, 2);
    let analyzer = estimate(&evidence, &target, Likelihood::Analyzer).unwrap();
    // A: (0.5/1)/(0.5/2) = 2; B: no fire, 1. Episode OIS = (2·1 + 1·1)/2 per robot, × 2 robots.
    assert!(close(score(&analyzer, Estimator::EpisodeOis), 3.0));
    // Exact: A's only evaluating step fires 0 on black, b = 0.5 · (½ · 1 + ½ · 0.9) (the fixed
    // transition is tried first half the time), π = 0.5. B stays twice on white: b = 0.9, π = 1.
    let exact = estimate(&evidence, &target, Likelihood::Exact).unwrap();
    let wa = 0.5 / (0.5 * (0.5 + 0.5 * 0.9));
    let wb = (1.0 / 0.9) * (1.0 / 0.9);
    assert!(close(score(&exact, Estimator::EpisodeOis), wa + wb));
}

#[test]
fn target_equal_to_behaviour_weighs_every_episode_one() {
    let data = hand_dataset();
    let evidence = Evidence::new(&data);
    for likelihood in [Likelihood::Exact, Likelihood::Analyzer] {
        let target = Target::identity(&data.machine);
        let p = evidence.key_probabilities(&target, likelihood);
        for w in evidence.weights(&p) {
            for lw in w.from_visit.iter().flatten() {
                assert_eq!(*lw, 0.0);
            }
            for (pi, b) in w.intervals {
                assert_eq!(pi, b);
            }
        }
        let e = estimate(&evidence, &target, likelihood).unwrap();
        let v = behaviour_values(&evidence);
        for s in &e.states {
            assert_eq!(
                s.wis.estimate,
                Estimate::Value(v[s.behaviour_state as usize].value.unwrap())
            );
            assert_eq!(
                s.pwis_paper.estimate,
                Estimate::Value(v[s.behaviour_state as usize].proportional.unwrap())
            );
        }
        // Normalised over every episode, the proportional values sum to naive.
        assert!(close(
            score(&e, Estimator::Pwis),
            score(&e, Estimator::Naive)
        ));
        assert_eq!(score(&e, Estimator::Wis), score(&e, Estimator::Naive));
        assert_eq!(score(&e, Estimator::Ois), score(&e, Estimator::Naive));
        assert!(close(score(&e, Estimator::EpisodeWis), 3.0));
        assert!(close(
            score(&e, Estimator::PwisPaper),
            2.0 * (9.0 / 8.0 + 0.75)
        ));
    }
}

#[test]
fn changing_a_transition_that_is_never_evaluated_changes_nothing() {
    use Ground::*;
    // S2 is unreachable: its transition is never evaluated.
    let text = "--nstates 3 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.5 \
                --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.25 \
                --s2 1 --n2 1 --n2x0 0 --c2x0 5 --p2x0 0.3";
    let m = machine(text);
    let a = floor(
        &m,
        &[
            (White, None),
            (Black, Some(0)),
            (Black, None),
            (White, None),
        ],
    );
    let b = floor(
        &m,
        &[(White, None), (Black, None), (Gray, None), (Gray, None)],
    );
    let data = dataset(vec![("r.bin".into(), dump(&m, 7, 3.0, &[a, b]))]);
    let evidence = Evidence::new(&data);
    let unchanged = estimate(&evidence, &Target::identity(&m), Likelihood::Exact).unwrap();
    for change in ["2.0.p=0.9", "2.0.p=0.0"] {
        let target = Target::new(&m, &set(change)).unwrap();
        let e = estimate(&evidence, &target, Likelihood::Exact).unwrap();
        assert_eq!(e.estimates, unchanged.estimates, "{change}");
    }
    // A transition that is evaluated does change something.
    let target = Target::new(&m, &set("1.0.p=0.9")).unwrap();
    let e = estimate(&evidence, &target, Likelihood::Exact).unwrap();
    assert_ne!(e.estimates, unchanged.estimates);
}

#[test]
fn removing_a_state_zeroes_episodes_that_enter_it() {
    let data = hand_dataset();
    let evidence = Evidence::new(&data);
    let remove = |state| {
        let t = removal(&data.machine, state);
        estimate(&evidence, &t, Likelihood::Exact).unwrap()
    };
    // Remove S1: S0 never leaves. A and C fire into S1 (weight 0); B stays on black twice
    // (×2 each: 1/0.5), D once. v_t(0) = (4·2 + 2·1)/6 = 5/3; V_b(0) = 3/2; Ḡ_T = 3/2.
    let e = remove(1);
    assert_eq!(e.removed, Some(1));
    assert!(close(score(&e, Estimator::Wis), 2.0 * 5.0 / 3.0));
    // GP of B = 2, of D = 1: (4·2 + 2·1)/6.
    assert!(close(score(&e, Estimator::Pwis), 2.0 * 5.0 / 3.0));
    assert!(close(score(&e, Estimator::EpisodeWis), 2.0 * 5.0 / 3.0));
    assert_eq!(e.get(Estimator::EpisodeWis).diagnostics.unwrap().nonzero, 2);

    // Remove S0: old S1 becomes the initial state and never leaves. From S1's first visit
    // A stays on grey (ratio 1), C fires back into S0 (0). v_t = 2, V_b = 3/2 → F_e = 2.
    let e = remove(0);
    assert!(close(score(&e, Estimator::Wis), 4.0));
    // Every whole episode starts in the removed state: no whole-episode estimate.
    assert_eq!(
        e.get(Estimator::EpisodeWis).score,
        Err(NoEstimate::Episodes(Undefined::ZeroWeights))
    );
    assert_eq!(e.skipped_states, Vec::<u8>::new());
}

#[test]
fn a_state_whose_episodes_all_weigh_zero_makes_the_paper_estimates_undefined() {
    use Ground::*;
    let m = machine(TWO_STATES);
    // Every episode fires into S1: removing S1 leaves no weight for S0.
    let a = floor(&m, &[(White, None), (Black, Some(0)), (Gray, None)]);
    let data = dataset(vec![("r.bin".into(), dump(&m, 1, 1.0, &[a]))]);
    let evidence = Evidence::new(&data);
    let t = removal(&m, 1);
    let e = estimate(&evidence, &t, Likelihood::Exact).unwrap();
    for method in [Estimator::Wis, Estimator::Pwis, Estimator::Ois] {
        assert_eq!(
            e.get(method).score,
            Err(NoEstimate::State {
                state: 0,
                reason: Undefined::ZeroWeights
            }),
            "{method}"
        );
    }
    assert!(e.get(Estimator::Naive).score.is_ok());
}

#[test]
fn unvisited_target_states_are_skipped() {
    use Ground::*;
    let m = machine(TWO_STATES);
    // Nobody ever reaches S1.
    let a = floor(&m, &[(White, None), (Gray, None), (White, None)]);
    let b = floor(&m, &[(White, None), (Black, None), (White, None)]);
    let data = dataset(vec![("r.bin".into(), dump(&m, 1, 2.0, &[a, b]))]);
    let evidence = Evidence::new(&data);
    let t = Target::new(&m, &set("0.0.p=0.75")).unwrap();
    let e = estimate(&evidence, &t, Likelihood::Exact).unwrap();
    assert_eq!(e.skipped_states, vec![1]);
    // Only S0 counts: weights A 1, B 0.25/0.5; all returns 1 → WIS 1 → F_e = 1 · Ḡ_T.
    assert!(close(score(&e, Estimator::Wis), 2.0));
}

#[test]
fn permuting_episodes_changes_nothing() {
    let m = machine(TWO_STATES);
    let [a, b, c, d] = hand_episodes(&m);
    let forward = dataset(vec![
        ("1.bin".into(), dump(&m, 1, 4.0, &[a.clone(), b.clone()])),
        ("2.bin".into(), dump(&m, 2, 2.0, &[c.clone(), d.clone()])),
    ]);
    let backward = dataset(vec![
        ("2.bin".into(), dump(&m, 2, 2.0, &[c, d])),
        ("1.bin".into(), dump(&m, 1, 4.0, &[a, b])),
    ]);
    let t = Target::new(&m, &set("0.0.p=0.3")).unwrap();
    let one = estimate(&Evidence::new(&forward), &t, Likelihood::Exact).unwrap();
    let two = estimate(&Evidence::new(&backward), &t, Likelihood::Exact).unwrap();
    assert_eq!(one.estimates, two.estimates);

    // Shuffled episodes inside the data set (bypassing the loader's ordering).
    let mut shuffled = forward.clone();
    shuffled.episodes.reverse();
    shuffled.episodes.swap(0, 2);
    let three = estimate(&Evidence::new(&shuffled), &t, Likelihood::Exact).unwrap();
    for (x, y) in one.estimates.iter().zip(&three.estimates) {
        assert!(close(x.score.unwrap(), y.score.unwrap()), "{}", x.method);
    }
}

#[test]
fn an_action_the_behaviour_cannot_take_is_reported_with_its_place() {
    use Ground::*;
    // S0 leaves for sure on black (β = 1): b(stay | black) = 0.
    let text = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 1 \
                --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.25";
    let m = machine(text);
    let a = floor(
        &m,
        &[(White, None), (Gray, None), (Black, Some(0)), (Gray, None)],
    );
    let data = dataset(vec![("r.bin".into(), dump(&m, 3, 1.0, &[a]))]);
    let evidence = Evidence::new(&data);
    let t = Target::new(&m, &set("0.0.p=0.5")).unwrap();
    let err = estimate(&evidence, &t, Likelihood::Exact).unwrap_err();
    assert_eq!((err.episode, err.step, err.state), (0, 2, 0));
    assert_eq!(err.action, Action::Stay);
    assert_eq!(err.run, 3);
    assert!(close(err.probability, 0.5));
    assert!(err.to_string().contains("b = 0"), "{err}");

    // A target transition the behaviour state does not have.
    let m = machine(TWO_STATES);
    let a = floor(&m, &[(White, None), (Gray, None), (Black, None)]);
    let data = dataset(vec![("r.bin".into(), dump(&m, 1, 1.0, &[a]))]);
    let extra = machine(
        "--nstates 2 --s0 0 --rwm0 5 --n0 2 --n0x0 0 --c0x0 0 --p0x0 0.5 \
         --n0x1 0 --c0x1 5 --p0x1 0.2 --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.25",
    );
    let t = Target::new(&m, &Modification::Machine(Box::new(extra))).unwrap();
    let err = estimate(&Evidence::new(&data), &t, Likelihood::Exact).unwrap_err();
    assert_eq!((err.episode, err.step, err.state), (0, 1, 0));
    assert_eq!(err.action, Action::Take(1));
}

#[test]
fn a_behaviour_parameter_is_flagged_and_changes_nothing() {
    let data = hand_dataset();
    let evidence = Evidence::new(&data);
    let t = Target::new(&data.machine, &set("0.rwm=10")).unwrap();
    assert_eq!(t.unobservable.len(), 1);
    assert!(t.unobservable[0]
        .to_string()
        .contains("traces do not support"));
    let e = estimate(&evidence, &t, Likelihood::Exact).unwrap();
    let unchanged = estimate(
        &evidence,
        &Target::identity(&data.machine),
        Likelihood::Exact,
    )
    .unwrap();
    assert_eq!(e.estimates, unchanged.estimates);
    assert_eq!(
        "0.rwm=10".parse::<Setting>().unwrap().site,
        ParamSite {
            state: 0,
            transition: None,
            param: Param::Rwm
        }
    );
}
