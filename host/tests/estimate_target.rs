//! Target machines and their correspondence to the behaviour machine.

#[path = "estimate_common/mod.rs"]
mod common;

use common::*;
use pfsm_host::estimate::{Modification, Setting, Target, TargetError};
use pfsm_shared::Action;

/// S0 → S1 (black), S0 → S2 (fixed); S1 → S0 (white); S2 → S0 (grey).
const THREE: &str = "--nstates 3 --s0 0 --rwm0 5 --n0 2 --n0x0 0 --c0x0 0 --p0x0 0.5 \
     --n0x1 1 --c0x1 5 --p0x1 0.1 --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.25 \
     --s2 1 --n2 1 --n2x0 1 --c2x0 1 --p2x0 0.3";

#[test]
fn a_removal_renumbers_states_and_drops_transitions_into_the_removed_state() {
    let m = machine(THREE);
    let t = removal(&m, 1);
    assert_eq!(t.removed, Some(1));
    assert_eq!(t.state_of(0), Some(0));
    assert_eq!(t.state_of(1), None);
    assert_eq!(t.state_of(2), Some(1));
    assert_eq!(t.behaviour_state_of(1), Some(2));
    // S0's transition 0 led into S1: no counterpart; transition 1 becomes 0.
    assert_eq!(t.action_of(0, Action::Take(0)), None);
    assert_eq!(t.action_of(0, Action::Take(1)), Some(Action::Take(0)));
    assert_eq!(
        t.behaviour_action_of(0, Action::Take(0)),
        Some(Action::Take(1))
    );
    assert_eq!(t.action_of(1, Action::Stay), None);
    assert_eq!(t.action_of(2, Action::Stay), Some(Action::Stay));
}

#[test]
fn a_target_string_with_one_state_fewer_is_recognised_as_a_removal() {
    let m = machine(THREE);
    let pruned = m.without_state(2).unwrap();
    // With a parameter changed as well.
    let pruned = pruned
        .with_param("1.0.p=0.6".parse::<Setting>().unwrap().site, 0.6)
        .unwrap();
    let t = Target::new(&m, &Modification::Machine(Box::new(pruned))).unwrap();
    assert_eq!(t.removed, Some(2));
    assert_eq!(t.action_of(0, Action::Take(0)), Some(Action::Take(0)));
    assert_eq!(t.action_of(0, Action::Take(1)), None);

    // Two identical states reached from S0: removing either gives the same shape.
    let twins = machine(
        "--nstates 3 --s0 0 --rwm0 5 --n0 2 --n0x0 0 --c0x0 5 --p0x0 0.5 \
         --n0x1 1 --c0x1 5 --p0x1 0.5 \
         --s1 1 --n1 1 --n1x0 0 --c1x0 5 --p1x0 0.5 --s2 1 --n2 1 --n2x0 0 --c2x0 5 --p2x0 0.5",
    );
    let pruned = twins.without_state(2).unwrap();
    assert_eq!(
        Target::new(&twins, &Modification::Machine(Box::new(pruned))).unwrap_err(),
        TargetError::AmbiguousRemoval {
            candidates: vec![1, 2]
        }
    );
}

#[test]
fn incompatible_targets_are_refused_with_the_reason() {
    let m = machine(THREE);
    // Removing S2 from THREE gives TWO_STATES' shape; behaviours swapped give no removal.
    assert_eq!(
        Target::new(&m, &Modification::Machine(Box::new(machine(TWO_STATES))))
            .unwrap()
            .removed,
        Some(2)
    );
    let two = machine(
        "--nstates 2 --s0 2 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.5 \
         --s1 0 --rwm1 5 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.25",
    );
    let one = machine("--nstates 1 --s0 1");
    assert_eq!(
        Target::new(&m, &Modification::Machine(Box::new(one))).unwrap_err(),
        TargetError::StateCount {
            behaviour: 3,
            target: 1
        }
    );
    // Same count, but S1's transition leads to S2 instead of S0.
    let moved = machine(
        "--nstates 3 --s0 0 --rwm0 5 --n0 2 --n0x0 0 --c0x0 0 --p0x0 0.5 \
         --n0x1 1 --c0x1 5 --p0x1 0.1 --s1 2 --n1 1 --n1x0 1 --c1x0 2 --p1x0 0.25 \
         --s2 1 --n2 1 --n2x0 1 --c2x0 1 --p2x0 0.3",
    );
    let err = Target::new(&m, &Modification::Machine(Box::new(moved))).unwrap_err();
    assert_eq!(
        err,
        TargetError::Destination {
            state: 1,
            transition: 0,
            behaviour: 0,
            target: 2
        }
    );
    assert!(err
        .to_string()
        .contains("cannot tell where the target would go"));
    // One state fewer but not a removal of any state.
    assert_eq!(
        Target::new(&m, &Modification::Machine(Box::new(two))).unwrap_err(),
        TargetError::NotARemoval
    );
    let err = Target::new(&m, &Modification::Set(vec!["0.0.w=3".parse().unwrap()])).unwrap_err();
    assert!(err.to_string().contains("no parameter 0.0.w"), "{err}");
    let err = Target::new(&m, &Modification::Set(vec!["0.0.p=1.5".parse().unwrap()])).unwrap_err();
    assert!(err.to_string().contains("outside"), "{err}");
}

#[test]
fn settings_parse_with_clear_errors() {
    let s: Setting = "1.0.p=0.3".parse().unwrap();
    assert_eq!(s.to_string(), "1.0.p=0.3");
    for (text, what) in [
        ("1.0.p", "no `=`"),
        ("1.0.p=x", "not a number"),
        ("a.0.p=1", "`a` is not a state number"),
        ("1.0.z=1", "unknown parameter `z`"),
        ("1.0.0.p=1", "wrong number"),
    ] {
        let err = text.parse::<Setting>().unwrap_err();
        assert!(err.contains(what), "{text}: {err}");
    }
}
