//! The probability of a logged action under a machine: exact, or the original analyzer's model.

use std::fmt;
use std::str::FromStr;

use pfsm_shared::observation::firing_probability;
use pfsm_shared::{Action, Machine, Observation, TransitionDistribution};

use super::target::Target;

/// What a step's probability depends on, besides the action: the state, whether it was just
/// entered, and (if not) what the conditions saw.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Context {
    /// The first step in a state: nothing is evaluated, the state stays for sure.
    Entering(u8),
    /// A step where the state's conditions are evaluated.
    Evaluating(u8, Observation),
}

impl Context {
    /// The behaviour state of the step.
    pub fn state(self) -> u8 {
        match self {
            Context::Entering(s) | Context::Evaluating(s, _) => s,
        }
    }
}

/// How the probability of an action is computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Likelihood {
    /// AutoMoDe's semantics: random order, first success wins, P(stay) = Π(1 − q); steps where
    /// nothing fired count too.
    #[default]
    Exact,
    /// The analyzer of Pagnozzi & Birattari's code base: only steps where a transition fired
    /// count, each with q_k / K (K outgoing transitions).
    Analyzer,
}

impl Likelihood {
    /// The names [`FromStr`] accepts (those of [`Likelihood::name`]).
    pub const NAMES: [&'static str; 2] = ["exact", "analyzer"];

    /// The name on the command line and in `--json` outputs.
    pub fn name(self) -> &'static str {
        match self {
            Likelihood::Exact => "exact",
            Likelihood::Analyzer => "analyzer",
        }
    }

    /// ln of the probability of `action` in `context` under `machine`, whose state `state`
    /// stands for the context's state (−∞ for probability 0).
    fn ln_probability(self, machine: &Machine, state: u8, context: Context, action: Action) -> f64 {
        let Some(state) = machine.state(state as usize) else {
            return f64::NEG_INFINITY;
        };
        match (self, context) {
            (_, Context::Entering(_)) => match action {
                Action::Stay => 0.0,
                Action::Take(_) => f64::NEG_INFINITY,
            },
            (Likelihood::Exact, Context::Evaluating(_, observation)) => {
                TransitionDistribution::of_state(state, observation, false)
                    .probability(action)
                    .ln()
            }
            (Likelihood::Analyzer, Context::Evaluating(_, observation)) => match action {
                Action::Stay => 0.0,
                Action::Take(k) => match state.transitions.get(k as usize) {
                    Some(t) => (firing_probability(&t.condition, observation)
                        / state.transitions.len() as f64)
                        .ln(),
                    None => f64::NEG_INFINITY,
                },
            },
        }
    }

    /// ln b: the behaviour machine's probability of the logged action.
    pub fn ln_behaviour(self, behaviour: &Machine, context: Context, action: Action) -> f64 {
        self.ln_probability(behaviour, context.state(), context, action)
    }

    /// ln π: the target's probability of the logged behaviour action, through the state and
    /// transition correspondence. A step in the removed state, or a transition with no
    /// counterpart (e.g. into the removed state), has π = 0.
    pub fn ln_target(self, target: &Target, context: Context, action: Action) -> f64 {
        let state = context.state();
        let (Some(ts), Some(ta)) = (target.state_of(state), target.action_of(state, action)) else {
            return f64::NEG_INFINITY;
        };
        self.ln_probability(&target.machine, ts, context, ta)
    }
}

impl fmt::Display for Likelihood {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A string that names no likelihood.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown likelihood `{given}` (one of: exact, analyzer)")]
pub struct UnknownLikelihood {
    /// The string given.
    pub given: String,
}

impl FromStr for Likelihood {
    type Err = UnknownLikelihood;

    fn from_str(s: &str) -> Result<Likelihood, UnknownLikelihood> {
        match s {
            "exact" => Ok(Likelihood::Exact),
            "analyzer" => Ok(Likelihood::Analyzer),
            _ => Err(UnknownLikelihood {
                given: s.to_owned(),
            }),
        }
    }
}

/// The actions that stand for `action` when firings name their destination only: every
/// transition of the context's state leading where `action` leads (just `action` otherwise).
pub fn same_destination(behaviour: &Machine, context: Context, action: Action) -> Vec<Action> {
    let (Action::Take(k), Some(state)) = (action, behaviour.state(context.state() as usize)) else {
        return vec![action];
    };
    let Some(to) = state.transitions.get(k as usize).map(|t| t.destination) else {
        return vec![action];
    };
    (0..state.transitions.len() as u8)
        .filter(|&j| state.transitions[j as usize].destination == to)
        .map(Action::Take)
        .collect()
}

/// ln Σ e^x over log probabilities (−∞ for none or all −∞); a single term is returned as it is.
pub fn ln_sum(terms: impl Iterator<Item = f64>) -> f64 {
    let terms: Vec<f64> = terms.collect();
    if let [one] = terms[..] {
        return one;
    }
    let top = terms.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if top == f64::NEG_INFINITY {
        return top;
    }
    top + terms.iter().map(|x| (x - top).exp()).sum::<f64>().ln()
}

/// An action the target takes where the behaviour never does: the traces cannot speak for it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unsupported {
    /// Index of the episode (in the data set's order) and step where it first matters.
    pub episode: usize,
    pub step: usize,
    pub run: u32,
    pub robot: u16,
    /// The behaviour state of the step.
    pub state: u8,
    pub observation: Observation,
    /// The target's action, numbered in the target state.
    pub action: Action,
    /// The target's probability of it.
    pub probability: f64,
}

impl fmt::Display for Unsupported {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "episode {} (run {}, robot {}), step {}, state {} (floor {}, {} neighbours): the target \
             takes {} with probability {:.6} but the behaviour never does (b = 0)",
            self.episode,
            self.run,
            self.robot,
            self.step,
            self.state,
            self.observation.ground.name(),
            self.observation.neighbours,
            crate::episode::action_name(self.action),
            self.probability
        )
    }
}

/// A target action with π > 0 and no behaviour action with b > 0, at an evaluating step in
/// behaviour state `s` (entering steps stay under both machines). Uses the exact distributions
/// whatever likelihood is chosen, since support is a property of the machines.
pub fn unsupported_action(
    behaviour: &Machine,
    target: &Target,
    s: u8,
    observation: Observation,
) -> Option<(Action, f64)> {
    let ts = target.state_of(s)?;
    let b = TransitionDistribution::of_state(&behaviour.states()[s as usize], observation, false);
    let t =
        TransitionDistribution::of_state(&target.machine.states()[ts as usize], observation, false);
    let actions = std::iter::once(Action::Stay).chain((0..t.len as u8).map(Action::Take));
    for action in actions {
        let pi = t.probability(action);
        if pi <= 0.0 {
            continue;
        }
        let b = target
            .behaviour_action_of(s, action)
            .map_or(0.0, |a| b.probability(a));
        if b <= 0.0 {
            return Some((action, pi));
        }
    }
    None
}
