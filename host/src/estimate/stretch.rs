//! How much longer the target stays in each state than the robots of the data did.
//!
//! The model follows a behaviour's observation chain for as long as the target runs it, but the
//! chain was fitted from the data's visits. Machines designed by racing switch state almost every
//! step (a median of about two steps per visit in the reproduction's subjects), so a target that
//! lowers a leaving probability asks what a behaviour does over visits the data never saw: where
//! a phototaxis robot ends up after a minute is not in two-step stints. This module measures that
//! extrapolation, so that an estimate can say when it rests on it.
//!
//! Per behaviour state s, over the evaluating steps the data hold in s (their own mix of floor
//! classes and neighbour counts), the mean probability of leaving under the behaviour machine,
//! ℓ_b(s), and under the target, ℓ_π(s). The stretch is ℓ_b(s) / ℓ_π(s): with geometric visits
//! the target's visits last that many times longer past their first step (∞: the target never
//! leaves s where the data were).

use pfsm_shared::{Action, MAX_STATES};

use super::evidence::Evidence;
use super::likelihood::{Context, Likelihood};
use super::target::Target;
use super::values::behaviour_values;

/// Stretches above this factor are reported as extrapolation (see docs/estimators.md for the
/// measurement behind it).
pub const EXTRAPOLATION: f64 = 3.0;

/// One behaviour state's visits in the data and under the target.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct VisitStretch {
    /// The behaviour state.
    pub state: u8,
    /// Visits in the data: episodes that start in the state, and transitions fired into it.
    pub visits: u64,
    /// Mean steps per visit in the data.
    pub data_visit: f64,
    /// ℓ_b / ℓ_π over the data's evaluating steps in the state (∞ when ℓ_π = 0).
    pub factor: f64,
}

impl VisitStretch {
    /// The target's expected steps per visit: the entering step, then the data's evaluating
    /// steps per visit stretched by the factor (∞ when the target never leaves).
    pub fn target_visit(&self) -> f64 {
        1.0 + (self.data_visit - 1.0).max(0.0) * self.factor
    }

    /// Whether the target's visits are long enough that the estimate extrapolates.
    pub fn extrapolates(&self) -> bool {
        self.factor > EXTRAPOLATION
    }
}

/// What the stretch needs of the data whatever the target, computed once per data set
/// ([`Evidence::stretch_basis`]): the evaluating contexts with their steps, the behaviour's
/// leaving mass Σ count · ℓ_b per state, and each visited state's visits as `pfsm values` counts
/// them.
#[derive(Clone, Debug, PartialEq)]
pub struct StretchBasis {
    contexts: Vec<(Context, f64)>,
    leave_b: [f64; MAX_STATES],
    /// (state, visits, mean steps per visit) of every visited state, in state order.
    visited: Vec<(u8, u64, f64)>,
}

impl StretchBasis {
    pub fn new(evidence: &Evidence) -> StretchBasis {
        let mut contexts = Vec::new();
        let mut leave_b = [0.0f64; MAX_STATES];
        for (context, count) in evidence.context_counts() {
            if let Context::Evaluating(..) = context {
                let count = count as f64;
                let b = Likelihood::Exact.ln_behaviour(&evidence.behaviour, context, Action::Stay);
                leave_b[context.state() as usize] += count * (1.0 - b.exp());
                contexts.push((context, count));
            }
        }
        let visited = behaviour_values(evidence)
            .iter()
            .filter_map(|v| Some((v.state, v.visits, v.mean_visit()?)))
            .collect();
        StretchBasis {
            contexts,
            leave_b,
            visited,
        }
    }
}

/// The stretch of every behaviour state the data visit and the target keeps, in state order.
pub fn visit_stretch(evidence: &Evidence, target: &Target) -> Vec<VisitStretch> {
    let basis = evidence.stretch_basis();
    // Σ count · ℓ_π over the evaluating steps (ℓ_b's are the basis').
    let mut leave_pi = [0.0f64; MAX_STATES];
    for &(context, count) in &basis.contexts {
        let pi = Likelihood::Exact.ln_target(target, context, Action::Stay);
        leave_pi[context.state() as usize] += count * (1.0 - pi.exp());
    }
    basis
        .visited
        .iter()
        .filter(|&&(state, ..)| target.state_of(state).is_some())
        .map(|&(state, visits, data_visit)| {
            let s = state as usize;
            let leave_b = basis.leave_b[s];
            // Equal leaving mass (an unchanged state) is exactly 1, without rounding.
            let factor = if leave_b == leave_pi[s] {
                1.0
            } else if leave_pi[s] > 0.0 {
                leave_b / leave_pi[s]
            } else {
                f64::INFINITY
            };
            VisitStretch {
                state,
                visits,
                data_visit,
                factor,
            }
        })
        .collect()
}

/// The state whose visits the target stretches most, if any state is stretched at all.
pub fn longest(stretches: &[VisitStretch]) -> Option<VisitStretch> {
    stretches
        .iter()
        .copied()
        .filter(|s| s.factor > 1.0)
        .max_by(|a, b| a.factor.total_cmp(&b.factor))
}
