//! The Chocolate-6S probabilistic finite-state machine: states, transitions, validation.
//!
//! Destinations are stored as absolute state indices; the relative encoding of AutoMoDe strings is
//! the business of [`crate::config`]. State 0 is the initial state.

use core::fmt;

use heapless::Vec;
use serde::{Deserialize, Serialize};

use crate::module::{Behaviour, Condition, ModuleKind, Param};

/// Most states a Chocolate-6S machine may have.
pub const MAX_STATES: usize = 6;
/// Most outgoing transitions a state may have.
pub const MAX_TRANSITIONS: usize = 4;

/// A transition: leave the current state for `destination` when `condition` fires.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Transition {
    /// Absolute index of the destination state.
    pub destination: u8,
    pub condition: Condition,
}

/// A state: a behaviour and its outgoing transitions, in the order they were written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct State {
    pub behaviour: Behaviour,
    pub transitions: Vec<Transition, MAX_TRANSITIONS>,
}

/// A validated machine. Build it with [`Machine::new`] (or parse it from a string) so that every
/// machine in the program satisfies the Chocolate-6S limits.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "MachineRepr")]
pub struct Machine {
    states: Vec<State, MAX_STATES>,
}

/// The wire form of a machine; deserialising goes through [`Machine::new`] so a decoded machine is
/// always valid.
#[derive(Deserialize)]
struct MachineRepr {
    states: Vec<State, MAX_STATES>,
}

impl TryFrom<MachineRepr> for Machine {
    type Error = MachineError;

    fn try_from(repr: MachineRepr) -> Result<Self, Self::Error> {
        Machine::new(&repr.states)
    }
}

/// Where in a machine a parameter sits, for errors and for `state.transition.param` addresses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ParamSite {
    pub state: u8,
    /// `None` for the state's behaviour parameter.
    pub transition: Option<u8>,
    pub param: Param,
}

impl fmt::Display for ParamSite {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.transition {
            Some(t) => write!(f, "{}.{}.{}", self.state, t, self.param.name()),
            None => write!(f, "{}.{}", self.state, self.param.name()),
        }
    }
}

/// Why a machine is not a valid Chocolate-6S machine.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum MachineError {
    /// A machine needs at least one state.
    NoStates,
    /// More than [`MAX_STATES`] states.
    TooManyStates { count: usize },
    /// More than [`MAX_TRANSITIONS`] transitions out of one state.
    TooManyTransitions { state: u8, count: usize },
    /// A transition leads back to its own state, which AutoMoDe cannot express.
    SelfLoop { state: u8, transition: u8 },
    /// A transition leads to a state that does not exist.
    DestinationOutOfRange {
        state: u8,
        transition: u8,
        destination: u8,
        states: u8,
    },
    /// A parameter is outside its legal range (or not a finite number).
    ParameterOutOfRange {
        site: ParamSite,
        value: f64,
        min: f64,
        max: f64,
    },
    /// A module id outside 0..6.
    UnknownModule {
        kind: ModuleKind,
        id: u32,
        state: u8,
        transition: Option<u8>,
    },
}

impl fmt::Display for MachineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            MachineError::NoStates => write!(f, "the machine has no states"),
            MachineError::TooManyStates { count } => {
                write!(f, "{count} states, at most {MAX_STATES} allowed")
            }
            MachineError::TooManyTransitions { state, count } => write!(
                f,
                "state {state} has {count} transitions, at most {MAX_TRANSITIONS} allowed"
            ),
            MachineError::SelfLoop { state, transition } => {
                write!(
                    f,
                    "transition {state}.{transition} loops back to its own state"
                )
            }
            MachineError::DestinationOutOfRange {
                state,
                transition,
                destination,
                states,
            } => {
                write!(
                    f,
                    "transition {state}.{transition} leads to state {destination}, but the machine has {states} states"
                )
            }
            MachineError::ParameterOutOfRange {
                site,
                value,
                min,
                max,
            } => {
                write!(f, "parameter {site} = {value} is outside {min}..={max}")
            }
            MachineError::UnknownModule {
                kind,
                id,
                state,
                transition,
            } => {
                let what = match kind {
                    ModuleKind::Behaviour => "behaviour",
                    ModuleKind::Condition => "condition",
                };
                match transition {
                    Some(t) => write!(
                        f,
                        "unknown {what} id {id} in transition {state}.{t} (ids are 0..5)"
                    ),
                    None => write!(f, "unknown {what} id {id} in state {state} (ids are 0..5)"),
                }
            }
        }
    }
}

impl core::error::Error for MachineError {}

impl State {
    /// A state from its behaviour and transitions, usable in constants (the build helper's
    /// emitted machines); at most [`MAX_TRANSITIONS`] transitions, checked at compile time.
    pub const fn new<const M: usize>(behaviour: Behaviour, transitions: [Transition; M]) -> State {
        State {
            behaviour,
            transitions: Vec::from_array(transitions),
        }
    }
}

impl Machine {
    /// A machine from states that [`Machine::validate`] already accepted, usable in constants:
    /// the firmware images' build scripts parse and validate their machine at build time
    /// (`crate::codegen`) and emit a call to this. Anything else builds machines with
    /// [`Machine::new`]; a machine passed here unvalidated runs as written (no memory is unsafe) but
    /// may break the Chocolate-6S rules.
    #[doc(hidden)]
    pub const fn from_validated<const N: usize>(states: [State; N]) -> Machine {
        Machine {
            states: Vec::from_array(states),
        }
    }

    /// Validates `states` and builds the machine.
    pub fn new(states: &[State]) -> Result<Machine, MachineError> {
        if states.is_empty() {
            return Err(MachineError::NoStates);
        }
        if states.len() > MAX_STATES {
            return Err(MachineError::TooManyStates {
                count: states.len(),
            });
        }
        let mut machine = Machine { states: Vec::new() };
        for state in states {
            // Cannot fail: the length was checked above.
            let _ = machine.states.push(state.clone());
        }
        machine.validate()?;
        Ok(machine)
    }

    /// Checks every Chocolate-6S rule; called by every constructor and after every edit.
    pub fn validate(&self) -> Result<(), MachineError> {
        let n = self.states.len();
        if n == 0 {
            return Err(MachineError::NoStates);
        }
        for (i, state) in self.states.iter().enumerate() {
            let i = i as u8;
            if let Some((param, value, range)) = state.behaviour.param() {
                if !range.contains(value) {
                    return Err(MachineError::ParameterOutOfRange {
                        site: ParamSite {
                            state: i,
                            transition: None,
                            param,
                        },
                        value,
                        min: range.min,
                        max: range.max,
                    });
                }
            }
            for (j, t) in state.transitions.iter().enumerate() {
                let j = j as u8;
                if t.destination == i {
                    return Err(MachineError::SelfLoop {
                        state: i,
                        transition: j,
                    });
                }
                if t.destination as usize >= n {
                    return Err(MachineError::DestinationOutOfRange {
                        state: i,
                        transition: j,
                        destination: t.destination,
                        states: n as u8,
                    });
                }
                let (p, range) = t.condition.p();
                let site = |param| ParamSite {
                    state: i,
                    transition: Some(j),
                    param,
                };
                if !range.contains(p) {
                    return Err(MachineError::ParameterOutOfRange {
                        site: site(Param::P),
                        value: p,
                        min: range.min,
                        max: range.max,
                    });
                }
                if let Some((w, range)) = t.condition.w() {
                    if !range.contains(w) {
                        return Err(MachineError::ParameterOutOfRange {
                            site: site(Param::W),
                            value: w,
                            min: range.min,
                            max: range.max,
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// The states, state 0 first (the initial state).
    pub fn states(&self) -> &[State] {
        &self.states
    }

    /// The state with index `i`, if it exists.
    pub fn state(&self, i: usize) -> Option<&State> {
        self.states.get(i)
    }

    /// Number of states.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Always false: a valid machine has at least one state.
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// Which states can ever act (indexed by state; states past [`Machine::len`] are false):
    /// those reachable from the initial state through the transitions. The others never run,
    /// whatever they hold.
    pub fn reachable(&self) -> [bool; MAX_STATES] {
        let mut seen = [false; MAX_STATES];
        let mut stack = [0u8; MAX_STATES];
        let mut pending = 1;
        seen[0] = true;
        while pending > 0 {
            pending -= 1;
            let s = stack[pending] as usize;
            for t in &self.states[s].transitions {
                let d = t.destination as usize;
                if !seen[d] {
                    seen[d] = true;
                    stack[pending] = t.destination;
                    pending += 1;
                }
            }
        }
        seen
    }

    /// The machine without state `r`: states above `r` move down by one, transitions into `r` are
    /// dropped, and if `r` was the initial state the lowest remaining state becomes initial.
    /// A state left without transitions simply never leaves.
    pub fn without_state(&self, r: usize) -> Result<Machine, RemoveStateError> {
        if r >= self.states.len() {
            return Err(RemoveStateError::NoSuchState {
                state: r,
                states: self.states.len(),
            });
        }
        if self.states.len() == 1 {
            return Err(RemoveStateError::LastState);
        }
        let mut states: Vec<State, MAX_STATES> = Vec::new();
        for (i, s) in self.states.iter().enumerate() {
            if i == r {
                continue;
            }
            let mut kept = State {
                behaviour: s.behaviour,
                transitions: Vec::new(),
            };
            for t in s.transitions.iter().filter(|t| t.destination as usize != r) {
                let destination = if (t.destination as usize) > r {
                    t.destination - 1
                } else {
                    t.destination
                };
                let _ = kept.transitions.push(Transition {
                    destination,
                    condition: t.condition,
                });
            }
            let _ = states.push(kept);
        }
        let machine = Machine { states };
        debug_assert!(machine.validate().is_ok());
        Ok(machine)
    }

    /// Where state `old` of this machine went in [`Machine::without_state`]`(r)`.
    pub fn state_after_removal(old: usize, r: usize) -> Option<usize> {
        match old.cmp(&r) {
            core::cmp::Ordering::Less => Some(old),
            core::cmp::Ordering::Equal => None,
            core::cmp::Ordering::Greater => Some(old - 1),
        }
    }

    /// The value of one parameter as written.
    pub fn param(&self, site: ParamSite) -> Option<f64> {
        let state = self.states.get(site.state as usize)?;
        match site.transition {
            None => match state.behaviour.param() {
                Some((p, v, _)) if p == site.param => Some(v),
                _ => None,
            },
            Some(t) => {
                let c = state.transitions.get(t as usize)?.condition;
                match site.param {
                    crate::module::Param::P => Some(c.p().0),
                    crate::module::Param::W => c.w().map(|(w, _)| w),
                    _ => None,
                }
            }
        }
    }

    /// A copy with one parameter changed, validated.
    pub fn with_param(&self, site: ParamSite, value: f64) -> Result<Machine, SetParamError> {
        let mut m = self.clone();
        let state = m
            .states
            .get_mut(site.state as usize)
            .ok_or(SetParamError::NoSuchSite { site })?;
        let ok = match site.transition {
            None => state.behaviour.set_param(site.param, value),
            Some(t) => match state.transitions.get_mut(t as usize) {
                Some(tr) => tr.condition.set_param(site.param, value),
                None => false,
            },
        };
        if !ok {
            return Err(SetParamError::NoSuchSite { site });
        }
        m.validate().map_err(SetParamError::Invalid)?;
        Ok(m)
    }
}

/// Why a state cannot be removed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RemoveStateError {
    NoSuchState {
        state: usize,
        states: usize,
    },
    /// Removing the only state would leave no machine.
    LastState,
}

impl fmt::Display for RemoveStateError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            RemoveStateError::NoSuchState { state, states } => {
                write!(f, "no state {state}: the machine has {states} states")
            }
            RemoveStateError::LastState => write!(f, "cannot remove the only state of a machine"),
        }
    }
}

impl core::error::Error for RemoveStateError {}

/// Why a parameter cannot be set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SetParamError {
    /// The machine has no such parameter (no such state, transition, or the module lacks it).
    NoSuchSite { site: ParamSite },
    /// The new value breaks a rule.
    Invalid(MachineError),
}

impl fmt::Display for SetParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SetParamError::NoSuchSite { site } => write!(f, "the machine has no parameter {site}"),
            SetParamError::Invalid(e) => write!(f, "{e}"),
        }
    }
}

impl core::error::Error for SetParamError {}
