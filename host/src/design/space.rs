//! The Chocolate-6S search space as irace sees it: a list of conditional parameters (AutoMoDe's
//! irace grammar, `grammar_generator.sh 6 4`), a configuration (the values of the active
//! parameters), and the exact correspondence between configurations and machines.
//!
//! Parameters, in sampling order (every parameter's conditions refer only to earlier ones):
//!
//! | parameter | type | domain | active when |
//! |---|---|---|---|
//! | `NumStates` | integer | 1..max_states | always |
//! | `S{i}` | categorical | 6 behaviours | i < NumStates |
//! | `RWM{i}` | integer | 1..100 | S{i} = Exploration |
//! | `ATT{i}` | real | 1..5 | S{i} = Attraction |
//! | `REP{i}` | real | 1..5 | S{i} = Repulsion |
//! | `NumConnections{i}` | integer | 1..max_transitions | S{i} active and NumStates > 1 |
//! | `N{i}x{j}` | integer | 0..NumStates−2 (dependent) | j < NumConnections{i} |
//! | `C{i}x{j}` | categorical | 6 conditions | j < NumConnections{i} |
//! | `P{i}x{j}` (β) | real | 0..1 | C{i}x{j} ∈ {black, grey, white floor, fixed probability} |
//! | `B{i}x{j}` (ξ) | integer | 1..10 | C{i}x{j} = neighbours count |
//! | `W{i}x{j}` (η) | real | 0..20 | C{i}x{j} = neighbours count |
//! | `BI{i}x{j}` (ξ) | integer | 1..10 | C{i}x{j} = inverted neighbours count |
//! | `WI{i}x{j}` (η) | real | 0..20 | C{i}x{j} = inverted neighbours count |
//!
//! 1 + 6·(5 + 4·7) = 199 parameters for Chocolate-6S, as in AutoMoDe's file: the two
//! neighbour-count conditions keep separate parameters, so each has its own sampling model.
//! `N{i}x{j}` is the relative destination of AutoMoDe strings (skipping the own state). Its domain
//! depends on `NumStates` (irace ≥ 3 dependent domain, as AutoMoDe's `depend_config.txt`
//! declares; the generator's literal `(0,3)` cannot reach a sixth state and names missing states
//! in smaller machines). β, ξ and ξ-inverted all print as `--p{i}x{j}`; at most one is active.
//! Real values are rounded to `digits` decimals (AutoMoDe's scenarios use 2), as irace does.

use std::fmt;

use pfsm_shared::machine::{MAX_STATES, MAX_TRANSITIONS};
use pfsm_shared::module::{
    Behaviour, Condition, BETA_RANGE, ETA_RANGE, GAIN_RANGE, RWM_RANGE, XI_RANGE,
};
use pfsm_shared::{Machine, MachineError, State, Transition};

/// Behaviour ids that carry a parameter (Exploration, Attraction, Repulsion).
const EXPLORATION: u8 = 0;
const ATTRACTION: u8 = 4;
const REPULSION: u8 = 5;

/// Which part of the machine a parameter decides.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParamId {
    /// Number of states.
    States,
    /// Behaviour of a state (module id).
    Behaviour { state: u8 },
    /// Exploration's `rwm`.
    Rwm { state: u8 },
    /// Attraction's `att`.
    Att { state: u8 },
    /// Repulsion's `rep`.
    Rep { state: u8 },
    /// Number of outgoing transitions of a state.
    Transitions { state: u8 },
    /// Relative destination of a transition (0..N−2, skipping the own state).
    Destination { state: u8, transition: u8 },
    /// Condition of a transition (module id).
    Condition { state: u8, transition: u8 },
    /// β of a floor or fixed-probability condition.
    Beta { state: u8, transition: u8 },
    /// ξ of a neighbour-count condition.
    Xi { state: u8, transition: u8 },
    /// η of a neighbour-count condition.
    Eta { state: u8, transition: u8 },
    /// ξ of an inverted neighbour-count condition.
    InvertedXi { state: u8, transition: u8 },
    /// η of an inverted neighbour-count condition.
    InvertedEta { state: u8, transition: u8 },
}

impl fmt::Display for ParamId {
    /// The parameter's name in AutoMoDe's irace parameter files.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ParamId::States => write!(f, "NumStates"),
            ParamId::Behaviour { state } => write!(f, "S{state}"),
            ParamId::Rwm { state } => write!(f, "RWM{state}"),
            ParamId::Att { state } => write!(f, "ATT{state}"),
            ParamId::Rep { state } => write!(f, "REP{state}"),
            ParamId::Transitions { state } => write!(f, "NumConnections{state}"),
            ParamId::Destination { state, transition } => write!(f, "N{state}x{transition}"),
            ParamId::Condition { state, transition } => write!(f, "C{state}x{transition}"),
            ParamId::Beta { state, transition } => write!(f, "P{state}x{transition}"),
            ParamId::Xi { state, transition } => write!(f, "B{state}x{transition}"),
            ParamId::Eta { state, transition } => write!(f, "W{state}x{transition}"),
            ParamId::InvertedXi { state, transition } => write!(f, "BI{state}x{transition}"),
            ParamId::InvertedEta { state, transition } => write!(f, "WI{state}x{transition}"),
        }
    }
}

/// The values a parameter may take.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Domain {
    /// Levels 0..levels (module ids).
    Categorical { levels: u8 },
    /// Integers min..=max.
    Integer { min: i64, max: i64 },
    /// Reals in [min, max], rounded to the space's digits.
    Real { min: f64, max: f64 },
}

impl Domain {
    /// True if `value` is a legal value of this domain (on the digit grid is not required).
    pub fn contains(&self, value: f64) -> bool {
        match *self {
            Domain::Categorical { levels } => {
                value.fract() == 0.0 && value >= 0.0 && value < levels as f64
            }
            Domain::Integer { min, max } => {
                value.fract() == 0.0 && value >= min as f64 && value <= max as f64
            }
            Domain::Real { min, max } => value >= min && value <= max,
        }
    }

    /// Width of a numeric domain; the initial spread of the sampling model is half of it.
    pub fn width(&self) -> f64 {
        match *self {
            Domain::Categorical { .. } => 0.0,
            Domain::Integer { min, max } => (max - min) as f64,
            Domain::Real { min, max } => max - min,
        }
    }
}

/// Limits of the search space.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SpaceConfig {
    /// Most states a machine may have (Chocolate 4, Chocolate-6S 6).
    pub max_states: usize,
    /// Most outgoing transitions per state (4 in both).
    pub max_transitions: usize,
    /// Decimals real parameters are rounded to (AutoMoDe's irace scenarios use 2).
    pub digits: u32,
}

impl SpaceConfig {
    /// Chocolate-6S, the space of the paper: 1..6 states, 1..4 transitions each, 2 decimals.
    pub const CHOCOLATE_6S: SpaceConfig = SpaceConfig {
        max_states: MAX_STATES,
        max_transitions: MAX_TRANSITIONS,
        digits: 2,
    };
    /// The original Chocolate: 1..4 states.
    pub const CHOCOLATE: SpaceConfig = SpaceConfig {
        max_states: 4,
        max_transitions: MAX_TRANSITIONS,
        digits: 2,
    };
}

impl Default for SpaceConfig {
    fn default() -> Self {
        SpaceConfig::CHOCOLATE_6S
    }
}

/// Why a space, a configuration or a machine does not fit.
#[derive(Clone, Debug, PartialEq)]
pub enum SpaceError {
    /// `max_states` outside 1..=6.
    StatesOutOfRange { max_states: usize },
    /// `max_transitions` outside 1..=4.
    TransitionsOutOfRange { max_transitions: usize },
    /// More decimals than an f64 holds reliably.
    TooManyDigits { digits: u32 },
    /// A configuration with the wrong number of entries.
    WrongLength { expected: usize, found: usize },
    /// An active parameter without a value.
    MissingValue { param: ParamId },
    /// An inactive parameter with a value.
    InactiveValue { param: ParamId, value: f64 },
    /// A value outside the parameter's domain.
    OutOfDomain { param: ParamId, value: f64 },
    /// A machine larger than the space allows.
    MachineTooLarge { states: usize, max_states: usize },
    /// A state with more transitions than the space allows.
    StateTooLarge {
        state: usize,
        transitions: usize,
        max_transitions: usize,
    },
    /// A state of a multi-state machine without transitions: the grammar has at least one.
    NoTransitions { state: usize },
    /// The machine a configuration describes is invalid (cannot happen for checked values).
    Machine(MachineError),
}

impl fmt::Display for SpaceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SpaceError::StatesOutOfRange { max_states } => {
                write!(f, "max_states = {max_states}, must be 1..={MAX_STATES}")
            }
            SpaceError::TransitionsOutOfRange { max_transitions } => write!(
                f,
                "max_transitions = {max_transitions}, must be 1..={MAX_TRANSITIONS}"
            ),
            SpaceError::TooManyDigits { digits } => {
                write!(f, "digits = {digits}, at most 10 supported")
            }
            SpaceError::WrongLength { expected, found } => write!(
                f,
                "configuration has {found} entries, the space has {expected} parameters"
            ),
            SpaceError::MissingValue { param } => {
                write!(f, "parameter {param} is active but has no value")
            }
            SpaceError::InactiveValue { param, value } => {
                write!(f, "parameter {param} is inactive but has the value {value}")
            }
            SpaceError::OutOfDomain { param, value } => {
                write!(f, "parameter {param} = {value} is outside its domain")
            }
            SpaceError::MachineTooLarge { states, max_states } => write!(
                f,
                "the machine has {states} states, the space at most {max_states}"
            ),
            SpaceError::StateTooLarge {
                state,
                transitions,
                max_transitions,
            } => write!(
                f,
                "state {state} has {transitions} transitions, the space at most {max_transitions}"
            ),
            SpaceError::NoTransitions { state } => write!(
                f,
                "state {state} has no transitions; in a multi-state machine the grammar needs 1..4"
            ),
            SpaceError::Machine(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for SpaceError {}

/// One candidate in irace's terms: a value for every active parameter, `None` for the others.
/// Categorical values are level indices, integers are whole numbers, reals are on the digit grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Configuration {
    values: Vec<Option<f64>>,
}

impl Configuration {
    /// A configuration with no value set, to be filled parameter by parameter.
    pub(crate) fn empty(len: usize) -> Self {
        Configuration {
            values: vec![None; len],
        }
    }

    /// Builds a configuration from raw values, one per parameter of the space; check it with
    /// [`Space::check`] (or [`Space::machine`]) before use.
    pub fn from_values(values: Vec<Option<f64>>) -> Self {
        Configuration { values }
    }

    /// The value of parameter `index`, `None` if it is inactive.
    pub fn get(&self, index: usize) -> Option<f64> {
        self.values.get(index).copied().flatten()
    }

    pub(crate) fn set(&mut self, index: usize, value: Option<f64>) {
        self.values[index] = value;
    }

    /// All values, in parameter order.
    pub fn values(&self) -> &[Option<f64>] {
        &self.values
    }
}

/// The search space: its limits and its parameters in sampling order.
#[derive(Clone, Debug, PartialEq)]
pub struct Space {
    config: SpaceConfig,
    params: Vec<ParamId>,
    /// Parameters per state block (behaviour, its three parameters, then transitions if any).
    block: usize,
}

/// Parameters of one transition: destination, condition, β, ξ, η, inverted ξ, inverted η.
const PER_TRANSITION: usize = 7;

/// Condition ids of the two neighbour-count conditions.
const NEIGHBOURS: u8 = 3;
const INVERTED_NEIGHBOURS: u8 = 4;

impl Space {
    /// Builds the space for the given limits.
    pub fn new(config: SpaceConfig) -> Result<Space, SpaceError> {
        if !(1..=MAX_STATES).contains(&config.max_states) {
            return Err(SpaceError::StatesOutOfRange {
                max_states: config.max_states,
            });
        }
        if !(1..=MAX_TRANSITIONS).contains(&config.max_transitions) {
            return Err(SpaceError::TransitionsOutOfRange {
                max_transitions: config.max_transitions,
            });
        }
        if config.digits > 10 {
            return Err(SpaceError::TooManyDigits {
                digits: config.digits,
            });
        }
        let mut params = vec![ParamId::States];
        for i in 0..config.max_states as u8 {
            params.extend([
                ParamId::Behaviour { state: i },
                ParamId::Rwm { state: i },
                ParamId::Att { state: i },
                ParamId::Rep { state: i },
            ]);
            // A one-state space has no transitions at all: those parameters could never be
            // active, and irace would still count them in N_param.
            if config.max_states > 1 {
                params.push(ParamId::Transitions { state: i });
                for j in 0..config.max_transitions as u8 {
                    let (state, transition) = (i, j);
                    params.extend([
                        ParamId::Destination { state, transition },
                        ParamId::Condition { state, transition },
                        ParamId::Beta { state, transition },
                        ParamId::Xi { state, transition },
                        ParamId::Eta { state, transition },
                        ParamId::InvertedXi { state, transition },
                        ParamId::InvertedEta { state, transition },
                    ]);
                }
            }
        }
        let block = (params.len() - 1) / config.max_states;
        Ok(Space {
            config,
            params,
            block,
        })
    }

    /// The limits the space was built with.
    pub fn config(&self) -> SpaceConfig {
        self.config
    }

    /// Number of parameters (irace's N_param; 199 for Chocolate-6S).
    pub fn len(&self) -> usize {
        self.params.len()
    }

    /// Always false: every space has at least `NumStates` and one behaviour.
    pub fn is_empty(&self) -> bool {
        self.params.is_empty()
    }

    /// The parameters in sampling order.
    pub fn params(&self) -> &[ParamId] {
        &self.params
    }

    /// Position of a parameter in [`Space::params`], if the space has it.
    pub fn index(&self, id: ParamId) -> Option<usize> {
        let state_base = |s: u8| 1 + s as usize * self.block;
        let transition_base = |s: u8, t: u8| state_base(s) + 5 + t as usize * PER_TRANSITION;
        let index = match id {
            ParamId::States => 0,
            ParamId::Behaviour { state } => state_base(state),
            ParamId::Rwm { state } => state_base(state) + 1,
            ParamId::Att { state } => state_base(state) + 2,
            ParamId::Rep { state } => state_base(state) + 3,
            ParamId::Transitions { state } => state_base(state) + 4,
            ParamId::Destination { state, transition } => transition_base(state, transition),
            ParamId::Condition { state, transition } => transition_base(state, transition) + 1,
            ParamId::Beta { state, transition } => transition_base(state, transition) + 2,
            ParamId::Xi { state, transition } => transition_base(state, transition) + 3,
            ParamId::Eta { state, transition } => transition_base(state, transition) + 4,
            ParamId::InvertedXi { state, transition } => transition_base(state, transition) + 5,
            ParamId::InvertedEta { state, transition } => transition_base(state, transition) + 6,
        };
        (self.params.get(index) == Some(&id)).then_some(index)
    }

    fn at(&self, id: ParamId) -> usize {
        self.index(id).expect("parameter of this space")
    }

    /// The widest domain of parameter `index`.
    pub fn domain(&self, index: usize) -> Domain {
        self.domain_of(self.params[index], self.config.max_states)
    }

    /// True if the domain of parameter `index` depends on earlier values (irace's dependent
    /// domains: only the destination, through `NumStates`). irace keeps the spread of such a
    /// parameter as a fraction of its actual domain.
    pub fn is_dependent(&self, index: usize) -> bool {
        matches!(self.params[index], ParamId::Destination { .. })
    }

    /// The domain of parameter `index` given the earlier values of `partial` (only the
    /// destination depends on them, through `NumStates`).
    pub fn domain_in(&self, index: usize, partial: &Configuration) -> Domain {
        let states = partial
            .get(0)
            .map_or(self.config.max_states, |n| n as usize);
        self.domain_of(self.params[index], states)
    }

    fn domain_of(&self, id: ParamId, states: usize) -> Domain {
        let int = |r: pfsm_shared::module::ParamRange| Domain::Integer {
            min: r.min as i64,
            max: r.max as i64,
        };
        let real = |r: pfsm_shared::module::ParamRange| Domain::Real {
            min: r.min,
            max: r.max,
        };
        match id {
            ParamId::States => Domain::Integer {
                min: 1,
                max: self.config.max_states as i64,
            },
            ParamId::Behaviour { .. } => Domain::Categorical {
                levels: Behaviour::COUNT,
            },
            ParamId::Rwm { .. } => int(RWM_RANGE),
            ParamId::Att { .. } | ParamId::Rep { .. } => real(GAIN_RANGE),
            ParamId::Transitions { .. } => Domain::Integer {
                min: 1,
                max: self.config.max_transitions as i64,
            },
            ParamId::Destination { .. } => Domain::Integer {
                min: 0,
                max: states.max(2) as i64 - 2,
            },
            ParamId::Condition { .. } => Domain::Categorical {
                levels: Condition::COUNT,
            },
            ParamId::Beta { .. } => real(BETA_RANGE),
            ParamId::Xi { .. } | ParamId::InvertedXi { .. } => int(XI_RANGE),
            ParamId::Eta { .. } | ParamId::InvertedEta { .. } => real(ETA_RANGE),
        }
    }

    /// True if parameter `index` is active given the earlier values of `partial`.
    pub fn is_active(&self, index: usize, partial: &Configuration) -> bool {
        let value = |id: ParamId| partial.get(self.at(id));
        let states = partial.get(0).unwrap_or(0.0);
        match self.params[index] {
            ParamId::States => true,
            ParamId::Behaviour { state } => states > state as f64,
            ParamId::Rwm { state } => {
                value(ParamId::Behaviour { state }) == Some(EXPLORATION as f64)
            }
            ParamId::Att { state } => {
                value(ParamId::Behaviour { state }) == Some(ATTRACTION as f64)
            }
            ParamId::Rep { state } => value(ParamId::Behaviour { state }) == Some(REPULSION as f64),
            ParamId::Transitions { state } => {
                value(ParamId::Behaviour { state }).is_some() && states > 1.0
            }
            ParamId::Destination { state, transition }
            | ParamId::Condition { state, transition } => {
                value(ParamId::Transitions { state }).is_some_and(|k| k > transition as f64)
            }
            ParamId::Beta { state, transition } => value(ParamId::Condition { state, transition })
                .is_some_and(|c| !Condition::id_takes_w(c as u8)),
            ParamId::Xi { state, transition } | ParamId::Eta { state, transition } => {
                value(ParamId::Condition { state, transition }) == Some(NEIGHBOURS as f64)
            }
            ParamId::InvertedXi { state, transition }
            | ParamId::InvertedEta { state, transition } => {
                value(ParamId::Condition { state, transition }) == Some(INVERTED_NEIGHBOURS as f64)
            }
        }
    }

    /// Rounds a real value to the space's digits, as irace does (`round(x, digits)`).
    pub fn round(&self, value: f64) -> f64 {
        let scale = 10f64.powi(self.config.digits as i32);
        (value * scale).round() / scale
    }

    /// Checks that a configuration has exactly the active parameters set, each in its domain.
    pub fn check(&self, configuration: &Configuration) -> Result<(), SpaceError> {
        if configuration.values.len() != self.len() {
            return Err(SpaceError::WrongLength {
                expected: self.len(),
                found: configuration.values.len(),
            });
        }
        for (index, &param) in self.params.iter().enumerate() {
            let value = configuration.get(index);
            match (self.is_active(index, configuration), value) {
                (true, None) => return Err(SpaceError::MissingValue { param }),
                (false, Some(value)) => return Err(SpaceError::InactiveValue { param, value }),
                (true, Some(value)) => {
                    if !self.domain_in(index, configuration).contains(value) {
                        return Err(SpaceError::OutOfDomain { param, value });
                    }
                }
                (false, None) => {}
            }
        }
        Ok(())
    }

    /// The machine a configuration describes.
    pub fn machine(&self, configuration: &Configuration) -> Result<Machine, SpaceError> {
        self.check(configuration)?;
        // A one-state space has no transition parameters: they read as inactive.
        let value = |id: ParamId| self.index(id).and_then(|i| configuration.get(i));
        let n = configuration.get(0).expect("checked") as usize;
        let mut states = Vec::with_capacity(n);
        for i in 0..n as u8 {
            let id = value(ParamId::Behaviour { state: i }).expect("checked") as u8;
            let param = value(ParamId::Rwm { state: i })
                .or(value(ParamId::Att { state: i }))
                .or(value(ParamId::Rep { state: i }))
                .unwrap_or(0.0);
            let behaviour = Behaviour::from_id(id, param).expect("checked");
            let mut state = State {
                behaviour,
                transitions: heapless::Vec::new(),
            };
            let k = value(ParamId::Transitions { state: i }).map_or(0, |k| k as u8);
            for j in 0..k {
                let (s, t) = (i, j);
                let relative = value(ParamId::Destination {
                    state: s,
                    transition: t,
                })
                .expect("checked") as u8;
                let c = value(ParamId::Condition {
                    state: s,
                    transition: t,
                })
                .expect("checked") as u8;
                let p = value(ParamId::Beta {
                    state: s,
                    transition: t,
                })
                .or(value(ParamId::Xi {
                    state: s,
                    transition: t,
                }))
                .or(value(ParamId::InvertedXi {
                    state: s,
                    transition: t,
                }))
                .expect("checked");
                let w = value(ParamId::Eta {
                    state: s,
                    transition: t,
                })
                .or(value(ParamId::InvertedEta {
                    state: s,
                    transition: t,
                }))
                .unwrap_or(0.0);
                let destination = if relative < i { relative } else { relative + 1 };
                let condition = Condition::from_id(c, p, w).expect("checked");
                // Cannot overflow: k ≤ max_transitions ≤ MAX_TRANSITIONS.
                let _ = state.transitions.push(Transition {
                    destination,
                    condition,
                });
            }
            states.push(state);
        }
        Machine::new(&states).map_err(SpaceError::Machine)
    }

    /// The configuration of a machine (the inverse of [`Space::machine`]), e.g. to start the
    /// design from a known machine.
    pub fn configuration(&self, machine: &Machine) -> Result<Configuration, SpaceError> {
        let n = machine.len();
        if n > self.config.max_states {
            return Err(SpaceError::MachineTooLarge {
                states: n,
                max_states: self.config.max_states,
            });
        }
        let mut c = Configuration::empty(self.len());
        let mut set = |id: ParamId, v: f64| c.set(self.at(id), Some(v));
        set(ParamId::States, n as f64);
        for (i, state) in machine.states().iter().enumerate() {
            let s = i as u8;
            set(ParamId::Behaviour { state: s }, state.behaviour.id() as f64);
            match state.behaviour {
                Behaviour::Exploration { rwm } => set(ParamId::Rwm { state: s }, rwm),
                Behaviour::Attraction { att } => set(ParamId::Att { state: s }, att),
                Behaviour::Repulsion { rep } => set(ParamId::Rep { state: s }, rep),
                _ => {}
            }
            if n == 1 {
                continue;
            }
            let k = state.transitions.len();
            if k == 0 {
                return Err(SpaceError::NoTransitions { state: i });
            }
            if k > self.config.max_transitions {
                return Err(SpaceError::StateTooLarge {
                    state: i,
                    transitions: k,
                    max_transitions: self.config.max_transitions,
                });
            }
            set(ParamId::Transitions { state: s }, k as f64);
            for (j, t) in state.transitions.iter().enumerate() {
                let (state, transition) = (s, j as u8);
                let d = t.destination;
                let relative = if d < s { d } else { d - 1 };
                set(ParamId::Destination { state, transition }, relative as f64);
                set(
                    ParamId::Condition { state, transition },
                    t.condition.id() as f64,
                );
                let p = t.condition.p().0;
                match (t.condition.w(), t.condition.id()) {
                    (Some((w, _)), NEIGHBOURS) => {
                        set(ParamId::Xi { state, transition }, p);
                        set(ParamId::Eta { state, transition }, w);
                    }
                    (Some((w, _)), _) => {
                        set(ParamId::InvertedXi { state, transition }, p);
                        set(ParamId::InvertedEta { state, transition }, w);
                    }
                    (None, _) => set(ParamId::Beta { state, transition }, p),
                }
            }
        }
        self.check(&c)?;
        Ok(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chocolate_6s_has_automodes_199_parameters() {
        let space = Space::new(SpaceConfig::CHOCOLATE_6S).unwrap();
        assert_eq!(space.len(), 199);
        assert_eq!(Space::new(SpaceConfig::CHOCOLATE).unwrap().len(), 133);
        for (i, &p) in space.params().iter().enumerate() {
            assert_eq!(space.index(p), Some(i), "{p}");
        }
    }

    #[test]
    fn parameters_follow_the_grammar_generators_order() {
        let space = Space::new(SpaceConfig::CHOCOLATE_6S).unwrap();
        let names: Vec<String> = space.params()[..20].iter().map(|p| p.to_string()).collect();
        let expected = "NumStates S0 RWM0 ATT0 REP0 NumConnections0 N0x0 C0x0 P0x0 B0x0 W0x0 \
                        BI0x0 WI0x0 N0x1 C0x1 P0x1 B0x1 W0x1 BI0x1 WI0x1";
        assert_eq!(names.join(" "), expected);
        assert_eq!(space.params()[34].to_string(), "S1");
        assert_eq!(space.params()[198].to_string(), "WI5x3");
        let dependent: Vec<usize> = (0..space.len())
            .filter(|&i| space.is_dependent(i))
            .collect();
        assert_eq!(dependent.len(), 24);
    }

    #[test]
    fn inverted_neighbour_counts_have_their_own_parameters() {
        let space = Space::new(SpaceConfig::CHOCOLATE_6S).unwrap();
        let text = "--nstates 2 --s0 0 --rwm0 5 --n0 2 --n0x0 0 --c0x0 3 --p0x0 4 --w0x0 2.5 \
                    --n0x1 0 --c0x1 4 --p0x1 7 --w0x1 11.25 --s1 1 --n1 1 --n1x0 0 --c1x0 5 --p1x0 0.3";
        let m = pfsm_shared::parse(text).unwrap();
        let c = space.configuration(&m).unwrap();
        let at = |id| c.get(space.index(id).unwrap());
        let (state, transition) = (0, 0);
        assert_eq!(at(ParamId::Xi { state, transition }), Some(4.0));
        assert_eq!(at(ParamId::Eta { state, transition }), Some(2.5));
        assert_eq!(at(ParamId::InvertedXi { state, transition }), None);
        let transition = 1;
        assert_eq!(at(ParamId::InvertedXi { state, transition }), Some(7.0));
        assert_eq!(at(ParamId::InvertedEta { state, transition }), Some(11.25));
        assert_eq!(at(ParamId::Xi { state, transition }), None);
        assert_eq!(space.machine(&c).unwrap(), m);
    }

    #[test]
    fn bad_limits_are_reported() {
        let bad = SpaceConfig {
            max_states: 7,
            ..SpaceConfig::CHOCOLATE_6S
        };
        assert_eq!(
            Space::new(bad),
            Err(SpaceError::StatesOutOfRange { max_states: 7 })
        );
    }

    #[test]
    fn canonical_machine_round_trips() {
        let space = Space::new(SpaceConfig::CHOCOLATE_6S).unwrap();
        let text = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 \
                    --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12";
        let m = pfsm_shared::parse(text).unwrap();
        let c = space.configuration(&m).unwrap();
        assert_eq!(space.machine(&c).unwrap(), m);
    }
}
