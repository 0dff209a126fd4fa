//! State pruning: every machine obtained by removing one state, estimated and ranked.

use super::evidence::Evidence;
use super::likelihood::Likelihood;
use super::paper::{evaluate, Estimation};
use super::target::{Modification, Target};
use crate::estimator::Estimator;

/// One removal and its estimates (`estimation.support` says whether the data support it).
#[derive(Clone, Debug, PartialEq)]
pub struct Removal {
    /// The behaviour state removed.
    pub state: u8,
    pub target: Target,
    pub estimation: Estimation,
}

impl Removal {
    /// The removal's estimated score under `method`, if there is one.
    pub fn score(&self, method: Estimator) -> Option<f64> {
        self.estimation.get(method).score.ok()
    }
}

/// Every single-state removal of the behaviour machine, best estimated score under `method`
/// first; removals without an estimate last, in state order. Empty for a one-state machine.
/// The analyzer's forms of `method` estimate under the analyzer's likelihood, whatever
/// `likelihood` says ([`Estimator::evaluated`]).
pub fn prune(evidence: &Evidence, likelihood: Likelihood, method: Estimator) -> Vec<Removal> {
    let likelihood = method.evaluated().1.unwrap_or(likelihood);
    let n = evidence.behaviour.len();
    let mut removals: Vec<Removal> = (0..n as u8)
        .filter_map(|state| {
            let modification = Modification::RemoveState {
                state,
                settings: Vec::new(),
            };
            // Removing an existing state of a machine with two or more states cannot fail.
            let target = Target::new(&evidence.behaviour, &modification).ok()?;
            let estimation = evaluate(evidence, &target, likelihood);
            Some(Removal {
                state,
                target,
                estimation,
            })
        })
        .collect();
    removals.sort_by(|a, b| match (a.score(method), b.score(method)) {
        (Some(x), Some(y)) => y.total_cmp(&x).then(a.state.cmp(&b.state)),
        (Some(_), None) => std::cmp::Ordering::Less,
        (None, Some(_)) => std::cmp::Ordering::Greater,
        (None, None) => a.state.cmp(&b.state),
    });
    removals
}
