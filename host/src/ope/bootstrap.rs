//! Bootstrap intervals of an estimate, resampling whole groups of episodes (the runs: robots of
//! one run share the arena and are not independent).

use super::episode::Episodes;
use super::estimate::{Start, Weighting};
use crate::stats::{bootstrap, Bootstrap, BootstrapError, BootstrapIntervals};

/// Percentile and BCa intervals of `weighting` from `start`, resampling `groups` (each a list of
/// episode indices). Resamples on which the estimate is undefined are left out and counted.
pub fn bootstrap_estimate(
    episodes: &Episodes,
    groups: &[Vec<usize>],
    start: Start,
    weighting: Weighting,
    config: &Bootstrap,
) -> Result<BootstrapIntervals, BootstrapError> {
    let mut selection = Vec::with_capacity(episodes.len());
    let statistic = |chosen: &[usize]| {
        selection.clear();
        for &group in chosen {
            selection.extend_from_slice(&groups[group]);
        }
        episodes
            .evaluate_selection(&selection, start)
            .get(weighting)
            .estimate
            .value()
    };
    bootstrap(groups.len(), statistic, config)
}
