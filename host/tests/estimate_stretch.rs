//! How much longer the target's visits last than the data's, on the hand-worked data set.

#[path = "estimate_common/mod.rs"]
mod common;

use common::*;
use pfsm_host::estimate::stretch::longest;
use pfsm_host::estimate::{visit_stretch, Evidence, Modification, Setting, Target};

fn set(text: &str) -> Modification {
    Modification::Set(vec![text.parse::<Setting>().unwrap()])
}

#[test]
fn the_behaviour_itself_stretches_nothing() {
    let data = hand_dataset();
    let evidence = Evidence::new(&data);
    let s = visit_stretch(&evidence, &Target::identity(&data.machine));
    assert_eq!(s.len(), 2);
    // The data's visits, as `pfsm values` counts them: S0 5 visits in 12 steps, S1 2 in 4.
    assert_eq!((s[0].visits, s[0].data_visit), (5, 2.4));
    assert_eq!((s[1].visits, s[1].data_visit), (2, 2.0));
    assert!(s.iter().all(|v| v.factor == 1.0 && !v.extrapolates()));
    assert_eq!(longest(&s), None);
}

#[test]
fn halving_the_only_exit_doubles_the_visits_past_their_first_step() {
    let data = hand_dataset();
    let evidence = Evidence::new(&data);
    // S0 leaves on black only: ℓ halves wherever the data were, whatever their floor mix.
    let target = Target::new(&data.machine, &set("0.0.p=0.25")).unwrap();
    let s = visit_stretch(&evidence, &target);
    assert!(close(s[0].factor, 2.0), "{:?}", s[0]);
    assert!(close(s[0].target_visit(), 1.0 + 1.4 * 2.0));
    assert_eq!(s[1].factor, 1.0);
    assert_eq!(longest(&s).map(|v| v.state), Some(0));
    assert!(!s[0].extrapolates());
    // A tenth of the exit is past the extrapolation threshold.
    let target = Target::new(&data.machine, &set("0.0.p=0.05")).unwrap();
    let s = visit_stretch(&evidence, &target);
    assert!(close(s[0].factor, 10.0), "{:?}", s[0]);
    assert!(s[0].extrapolates());
    // A faster exit shortens the visits: no state is stretched.
    let target = Target::new(&data.machine, &set("0.0.p=1")).unwrap();
    let s = visit_stretch(&evidence, &target);
    assert!(close(s[0].factor, 0.5), "{:?}", s[0]);
    assert_eq!(longest(&s), None);
}

#[test]
fn removing_the_destination_of_the_only_exit_makes_the_state_absorbing() {
    let data = hand_dataset();
    let evidence = Evidence::new(&data);
    let target = Target::new(
        &data.machine,
        &Modification::RemoveState {
            state: 1,
            settings: Vec::new(),
        },
    )
    .unwrap();
    let s = visit_stretch(&evidence, &target);
    // The removed state is not reported; S0 never leaves where the data were.
    assert_eq!(s.len(), 1);
    assert_eq!(s[0].state, 0);
    assert_eq!(s[0].factor, f64::INFINITY);
    assert_eq!(s[0].target_visit(), f64::INFINITY);
    assert!(s[0].extrapolates());
}
