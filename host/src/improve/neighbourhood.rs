//! The Chocolate-6S neighbourhood of a machine: every single change the grammar allows and the
//! traces of the machine can be asked about.
//!
//! - every single-state removal ([`Machine::without_state`]);
//! - every transition's β moved to [`BETA_MOVES`] other values of irace's two-decimal grid, drawn
//!   around the current one (a normal of spread [`BETA_SPREAD`] truncated to [0, 1]), and every
//!   ξ moved to the integers within [`XI_STEPS`] of the current one (in 1..10);
//! - every transition removed, where its state keeps at least one (the grammar has 1..4);
//! - every condition's type changed where its parameters carry over: among the floor and
//!   fixed-probability conditions (β), and between the two neighbour counts (ξ, η).
//!
//! Neighbours outside the search space (e.g. a removal leaving a state without transitions,
//! which the grammar cannot express) are left out. The order is fixed (removals, parameter
//! moves, transition removals, condition changes, each by state and transition) and the drawn β
//! values depend only on the seed and the machine, so the same seed gives the same list.
//!
//! Each neighbour carries the estimation target saying how its states and transitions map onto
//! the current machine's. A transition removal is estimated as the same transition with a
//! condition that never fires (fixed probability 0): under AutoMoDe's semantics (transitions
//! tried in random order, first firing taken) a transition that never fires changes nothing, so
//! the two machines act identically, and the same-states target keeps every logged firing
//! addressable.

use std::fmt;

use pfsm_shared::{Condition, Machine, Param, ParamSite, State};
use rand_core::{RngCore, SeedableRng};
use rand_pcg::Pcg64;

use crate::design::{Space, SpaceConfig};
use crate::estimate::{Modification, Setting, Target};

/// Other β values drawn per transition.
pub const BETA_MOVES: usize = 4;
/// Spread of the normal the β moves are drawn from.
pub const BETA_SPREAD: f64 = 0.15;
/// ξ moves: every integer within this distance of the current ξ.
pub const XI_STEPS: i64 = 2;

/// One change to the current machine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Change {
    RemoveState {
        state: u8,
    },
    /// β (or ξ, for a neighbour count) of a transition set to `to`.
    MoveParameter {
        state: u8,
        transition: u8,
        from: f64,
        to: f64,
    },
    RemoveTransition {
        state: u8,
        transition: u8,
    },
    /// The condition's type (module id) changed, its parameters kept.
    ConditionType {
        state: u8,
        transition: u8,
        from: u8,
        to: u8,
    },
}

impl Change {
    /// The kind, for tables: `remove-state`, `move`, `remove-transition`, `condition`.
    pub fn kind(&self) -> &'static str {
        match self {
            Change::RemoveState { .. } => "remove-state",
            Change::MoveParameter { .. } => "move",
            Change::RemoveTransition { .. } => "remove-transition",
            Change::ConditionType { .. } => "condition",
        }
    }
}

impl fmt::Display for Change {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Change::RemoveState { state } => write!(f, "remove state {state}"),
            Change::MoveParameter {
                state,
                transition,
                from,
                to,
            } => write!(f, "{state}.{transition}.p {from} -> {to}"),
            Change::RemoveTransition { state, transition } => {
                write!(f, "remove transition {state}.{transition}")
            }
            Change::ConditionType {
                state,
                transition,
                from,
                to,
            } => {
                let name = |id: u8| Condition::from_id(id, 0.0, 0.0).map_or("?", |c| c.name());
                write!(f, "{state}.{transition} {} -> {}", name(from), name(to))
            }
        }
    }
}

/// A neighbour: the change, the machine to simulate, and the target to estimate it with.
#[derive(Clone, Debug, PartialEq)]
pub struct Neighbour {
    pub change: Change,
    pub machine: Machine,
    /// The machine as seen from the current machine's traces (for a transition removal, the
    /// never-firing equivalent; otherwise `machine` itself).
    pub target: Target,
}

/// Every neighbour of `machine` in the Chocolate-6S space, in a fixed order; `seed` draws the
/// β moves.
pub fn neighbourhood(machine: &Machine, seed: u64) -> Vec<Neighbour> {
    let space = Space::new(SpaceConfig::CHOCOLATE_6S).expect("the Chocolate-6S space is valid");
    let in_space = |m: &Machine| space.configuration(m).is_ok();
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut out = Vec::new();
    let mut push = |change: Change, simulated: Machine, modification: Modification| {
        if !in_space(&simulated) {
            return;
        }
        // Every change below keeps the destinations (or is a removal), so this cannot fail.
        if let Ok(target) = Target::new(machine, &modification) {
            out.push(Neighbour {
                change,
                machine: simulated,
                target,
            });
        }
    };

    for r in 0..machine.len() {
        if let Ok(m) = machine.without_state(r) {
            let modification = Modification::RemoveState {
                state: r as u8,
                settings: Vec::new(),
            };
            push(Change::RemoveState { state: r as u8 }, m, modification);
        }
    }
    for (s, state) in machine.states().iter().enumerate() {
        for (t, tr) in state.transitions.iter().enumerate() {
            let (current, _) = tr.condition.p();
            let values = match tr.condition.w() {
                Some(_) => xi_moves(current),
                None => beta_moves(current, &space, &mut rng),
            };
            for to in values {
                let site = ParamSite {
                    state: s as u8,
                    transition: Some(t as u8),
                    param: Param::P,
                };
                let Ok(m) = machine.with_param(site, to) else {
                    continue;
                };
                let change = Change::MoveParameter {
                    state: s as u8,
                    transition: t as u8,
                    from: current,
                    to,
                };
                push(
                    change,
                    m,
                    Modification::Set(vec![Setting { site, value: to }]),
                );
            }
        }
    }
    for (s, state) in machine.states().iter().enumerate() {
        if state.transitions.len() < 2 {
            continue;
        }
        for t in 0..state.transitions.len() {
            let Some(removed) = edit(machine, s, |st| {
                st.transitions.remove(t);
            }) else {
                continue;
            };
            let Some(silent) = edit(machine, s, |st| {
                st.transitions[t].condition = Condition::FixedProbability { beta: 0.0 };
            }) else {
                continue;
            };
            let change = Change::RemoveTransition {
                state: s as u8,
                transition: t as u8,
            };
            push(change, removed, Modification::Machine(Box::new(silent)));
        }
    }
    for (s, state) in machine.states().iter().enumerate() {
        for (t, tr) in state.transitions.iter().enumerate() {
            let from = tr.condition.id();
            let (p, _) = tr.condition.p();
            let w = tr.condition.w().map_or(0.0, |(w, _)| w);
            for to in condition_alternatives(from) {
                let Some(condition) = Condition::from_id(to, p, w) else {
                    continue;
                };
                let Some(m) = edit(machine, s, |st| st.transitions[t].condition = condition) else {
                    continue;
                };
                let change = Change::ConditionType {
                    state: s as u8,
                    transition: t as u8,
                    from,
                    to,
                };
                push(change, m.clone(), Modification::Machine(Box::new(m)));
            }
        }
    }
    out
}

/// `machine` with state `s` edited, if the result is a valid machine.
fn edit(machine: &Machine, s: usize, f: impl FnOnce(&mut State)) -> Option<Machine> {
    let mut states: Vec<State> = machine.states().to_vec();
    f(&mut states[s]);
    Machine::new(&states).ok()
}

/// Condition types sharing `id`'s parameters: β for the floors and the fixed probability, ξ and
/// η for the two neighbour counts.
fn condition_alternatives(id: u8) -> Vec<u8> {
    let group: &[u8] = if Condition::id_takes_w(id) {
        &[3, 4]
    } else {
        &[0, 1, 2, 5]
    };
    group.iter().copied().filter(|&c| c != id).collect()
}

/// Up to [`BETA_MOVES`] distinct grid values other than `current`, drawn from a normal around it
/// truncated to [0, 1] (rejection; a value already drawn is drawn again, at most 64 tries each).
fn beta_moves(current: f64, space: &Space, rng: &mut Pcg64) -> Vec<f64> {
    let current = space.round(current);
    let mut out: Vec<f64> = Vec::with_capacity(BETA_MOVES);
    let mut tries = 0;
    while out.len() < BETA_MOVES && tries < 64 * BETA_MOVES {
        tries += 1;
        let x = current + BETA_SPREAD * normal(rng);
        if !(0.0..=1.0).contains(&x) {
            continue;
        }
        let v = space.round(x);
        if v != current && !out.contains(&v) {
            out.push(v);
        }
    }
    out
}

/// The integers within [`XI_STEPS`] of ξ, in 1..10, other than ξ itself.
fn xi_moves(current: f64) -> Vec<f64> {
    let c = current.trunc() as i64;
    (c - XI_STEPS..=c + XI_STEPS)
        .filter(|&v| v != c && (1..=10).contains(&v))
        .map(|v| v as f64)
        .collect()
}

/// A standard normal deviate (Box–Muller).
fn normal(rng: &mut Pcg64) -> f64 {
    let u1 = (1.0 - unit(rng)).max(f64::MIN_POSITIVE);
    let u2 = unit(rng);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A uniform deviate in [0, 1) with 53 random bits.
pub(crate) fn unit(rng: &mut Pcg64) -> f64 {
    (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    const CANONICAL: &str = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 \
                             --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12";

    #[test]
    fn canonical_neighbourhood() {
        let m = pfsm_shared::parse(CANONICAL).unwrap();
        let n = neighbourhood(&m, 7);
        // Removing either state leaves one state (no transitions needed): 2 removals; 4 β
        // moves per transition; no transition removal (one each); 3 condition types each.
        let kinds: Vec<&str> = n.iter().map(|x| x.change.kind()).collect();
        assert_eq!(kinds.iter().filter(|k| **k == "remove-state").count(), 2);
        assert_eq!(kinds.iter().filter(|k| **k == "move").count(), 8);
        assert_eq!(
            kinds.iter().filter(|k| **k == "remove-transition").count(),
            0
        );
        assert_eq!(kinds.iter().filter(|k| **k == "condition").count(), 6);
        for x in &n {
            assert_ne!(x.machine, m, "{}", x.change);
            if let Change::MoveParameter { to, .. } = x.change {
                assert_eq!((to * 100.0).round() / 100.0, to);
                assert!((0.0..=1.0).contains(&to));
            }
        }
        assert_eq!(n, neighbourhood(&m, 7));
        assert_ne!(n, neighbourhood(&m, 8));
    }

    #[test]
    fn transition_removal_is_estimated_as_a_silent_transition() {
        let text = "--nstates 2 --s0 0 --rwm0 5 --n0 2 --n0x0 0 --c0x0 0 --p0x0 0.54 \
                    --n0x1 0 --c0x1 3 --p0x1 4 --w0x1 2.5 --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12";
        let m = pfsm_shared::parse(text).unwrap();
        let n = neighbourhood(&m, 1);
        let removal = n
            .iter()
            .find(|x| {
                x.change
                    == Change::RemoveTransition {
                        state: 0,
                        transition: 1,
                    }
            })
            .unwrap();
        assert_eq!(removal.machine.states()[0].transitions.len(), 1);
        assert_eq!(removal.target.machine.states()[0].transitions.len(), 2);
        assert_eq!(
            removal.target.machine.states()[0].transitions[1].condition,
            Condition::FixedProbability { beta: 0.0 }
        );
        // ξ moves are the integers 2..6 but 4; the neighbour count's type flips to inverted.
        let xi: Vec<f64> = n
            .iter()
            .filter_map(|x| match x.change {
                Change::MoveParameter {
                    state: 0,
                    transition: 1,
                    to,
                    ..
                } => Some(to),
                _ => None,
            })
            .collect();
        assert_eq!(xi, vec![2.0, 3.0, 5.0, 6.0]);
        assert!(n.iter().any(|x| x.change
            == Change::ConditionType {
                state: 0,
                transition: 1,
                from: 3,
                to: 4
            }));
    }
}
