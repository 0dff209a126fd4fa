//! The model estimate's structural error, calibrated on simulated truths.
//!
//! The bootstrap over runs says how much the model estimate would move with other runs of the
//! same machine. It says nothing about the model's assumptions: a Markov chain of what a robot
//! sees per behaviour cannot know that a state made absorbing strands the robots at a wall, or
//! that the swarm clumps differently under the target. On the reproductions those errors are
//! three to five times the bootstrap's half-width at the 85th percentile, so a bootstrap
//! interval holds the truth in under half of the cases.
//!
//! An interval for the truth adds a structural term proportional to the behaviour's score, in
//! quadrature with each side of the bootstrap interval:
//! [m − √(d_lo² + (b·|F|)²), m + √(d_hi² + (b·|F|)²)], with m the model estimate, d_lo and d_hi
//! the bootstrap interval's distances from it and F the naive estimate. The factor b is fitted
//! per kind of change (state removal, parameter change) on modified machines whose truth was
//! simulated, as a split-conformal quantile: each case needs the smallest b_i that covers its
//! truth, and b is the ⌈level·(n + 1)⌉-th smallest b_i (Vovk, Gammerman & Shafer, *Algorithmic
//! Learning in a Random World*, 2005; Lei et al., "Distribution-free predictive inference for
//! regression", JASA 2018). With exchangeable cases, a new case's interval then holds its truth
//! with probability at least `level`. The reproduction fits b (`structural-error.json`) and
//! measures coverage leaving each studied machine's own cases out of the fit.

use serde::{Deserialize, Serialize};

/// The kind of change a target makes: the two are calibrated separately, since a removal can
/// change the dynamics far more than a parameter change.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Change {
    Removal,
    Parameter,
}

/// One modified machine with a simulated truth: what the fit needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CalibrationCase {
    pub estimate: f64,
    /// The bootstrap interval of the estimate.
    pub interval: (f64, f64),
    /// The behaviour's score (the naive estimate).
    pub naive: f64,
    pub truth: f64,
}

impl CalibrationCase {
    /// The smallest factor whose interval holds the truth (∞ when no factor does: a behaviour
    /// scoring 0 gives no structural term).
    pub fn needed(&self) -> f64 {
        let (d, h) = if self.truth >= self.estimate {
            (self.truth - self.estimate, self.interval.1 - self.estimate)
        } else {
            (self.estimate - self.truth, self.estimate - self.interval.0)
        };
        let h = h.max(0.0);
        if d <= h {
            return 0.0;
        }
        let scale = self.naive.abs();
        if scale == 0.0 {
            return f64::INFINITY;
        }
        (d * d - h * h).sqrt() / scale
    }
}

/// The fitted factor of one kind of change.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Factor {
    /// b: the structural term is b·|F|.
    pub factor: f64,
    /// Cases it was fitted on.
    pub cases: usize,
}

/// Fewer cases than this give no fit: the conformal quantile of a 95% level needs 19 cases to
/// be finite at all, and a few more to be stable.
pub const MIN_CASES: usize = 20;

/// The structural-error calibration of the model estimate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StructuralError {
    /// The coverage the factors were fitted for.
    pub level: f64,
    pub removal: Option<Factor>,
    pub parameter: Option<Factor>,
    /// Both kinds together: the factor of a kind with too few cases of its own.
    pub pooled: Option<Factor>,
    /// Where the cases came from.
    pub source: String,
}

/// Why a calibration cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum StructuralErrorError {
    #[error("{path}: {source}")]
    Read {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a structural-error calibration: {source}")]
    Parse {
        path: std::path::PathBuf,
        source: serde_json::Error,
    },
    #[error("{path}: level {level} is not between 0 and 1, or a factor is negative or not finite")]
    Invalid {
        path: std::path::PathBuf,
        level: f64,
    },
}

/// The split-conformal factor for `cases` at `level` (`None`: too few cases, or the quantile
/// falls beyond the cases).
pub fn fit_factor(cases: &[CalibrationCase], level: f64) -> Option<Factor> {
    if cases.len() < MIN_CASES {
        return None;
    }
    let mut needed: Vec<f64> = cases.iter().map(CalibrationCase::needed).collect();
    needed.sort_by(f64::total_cmp);
    let rank = (level * (cases.len() + 1) as f64).ceil() as usize;
    let factor = *needed.get(rank.checked_sub(1)?)?;
    factor.is_finite().then_some(Factor {
        factor,
        cases: cases.len(),
    })
}

impl StructuralError {
    /// Fits both kinds from their cases.
    pub fn fit(
        removals: &[CalibrationCase],
        parameters: &[CalibrationCase],
        level: f64,
        source: String,
    ) -> StructuralError {
        let both: Vec<CalibrationCase> = removals.iter().chain(parameters).copied().collect();
        StructuralError {
            level,
            removal: fit_factor(removals, level),
            parameter: fit_factor(parameters, level),
            pooled: fit_factor(&both, level),
            source,
        }
    }

    /// The factor of `change`: its own, else the pooled one.
    pub fn factor(&self, change: Change) -> Option<f64> {
        match change {
            Change::Removal => self.removal,
            Change::Parameter => self.parameter,
        }
        .or(self.pooled)
        .map(|f| f.factor)
    }

    /// The factor of `change` in words: its value, and whether it is the pooled one.
    pub fn describe(&self, change: Change) -> String {
        let own = match change {
            Change::Removal => self.removal,
            Change::Parameter => self.parameter,
        };
        match (own, self.pooled) {
            (Some(f), _) => format!("b = {:.3} from {} cases", f.factor, f.cases),
            (None, Some(f)) => format!(
                "b = {:.3} from {} cases of both kinds (too few of this kind)",
                f.factor, f.cases
            ),
            (None, None) => "too few cases for a factor".to_owned(),
        }
    }

    /// The interval for the truth of an estimate of this kind, within the score's `range`
    /// (`None` without a factor).
    pub fn widen(
        &self,
        change: Change,
        estimate: f64,
        interval: (f64, f64),
        naive: f64,
        range: (f64, f64),
    ) -> Option<(f64, f64)> {
        self.factor(change)
            .map(|b| clamp(widen(b, estimate, interval, naive), range))
    }

    /// Reads a calibration written by `pfsm reproduce`.
    pub fn read(path: &std::path::Path) -> Result<StructuralError, StructuralErrorError> {
        let text = std::fs::read_to_string(path).map_err(|source| StructuralErrorError::Read {
            path: path.to_owned(),
            source,
        })?;
        let s: StructuralError =
            serde_json::from_str(&text).map_err(|source| StructuralErrorError::Parse {
                path: path.to_owned(),
                source,
            })?;
        let bad = |f: Option<Factor>| f.is_some_and(|f| !(f.factor.is_finite() && f.factor >= 0.0));
        if !(s.level > 0.0 && s.level < 1.0) || bad(s.removal) || bad(s.parameter) || bad(s.pooled)
        {
            return Err(StructuralErrorError::Invalid {
                path: path.to_owned(),
                level: s.level,
            });
        }
        Ok(s)
    }
}

/// The calibrations that come with pfsm, per mission and world: fitted by `pfsm reproduce` (see
/// `data/structural-error/README.md` for the runs), `None` for a mission without one.
pub fn builtin(
    mission: pfsm_shared::trace::MissionKind,
    world: super::world::WorldSource,
) -> Option<StructuralError> {
    use super::world::WorldSource;
    use pfsm_shared::trace::MissionKind;
    let text = match (mission, world) {
        (MissionKind::Foraging, WorldSource::Simulated) => {
            include_str!("../../../data/structural-error/foraging.json")
        }
        (MissionKind::Foraging, WorldSource::Traces) => {
            include_str!("../../../data/structural-error/foraging-traces.json")
        }
        (MissionKind::Aggregation, WorldSource::Simulated) => {
            include_str!("../../../data/structural-error/aggregation.json")
        }
        (MissionKind::Aggregation, WorldSource::Traces) => {
            include_str!("../../../data/structural-error/aggregation-traces.json")
        }
        (MissionKind::GridExploration, _) => return None,
    };
    serde_json::from_str(text).ok()
}

/// `interval` cut to the score's `range` (a score the mission cannot give is no possible truth).
pub fn clamp(interval: (f64, f64), range: (f64, f64)) -> (f64, f64) {
    (
        interval.0.clamp(range.0, range.1),
        interval.1.clamp(range.0, range.1),
    )
}

/// The bootstrap interval of `estimate` widened by the structural term b·|naive|.
pub fn widen(b: f64, estimate: f64, interval: (f64, f64), naive: f64) -> (f64, f64) {
    let term = b * naive.abs();
    let lo = (estimate - interval.0).max(0.0);
    let hi = (interval.1 - estimate).max(0.0);
    (estimate - lo.hypot(term), estimate + hi.hypot(term))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(estimate: f64, lo: f64, hi: f64, naive: f64, truth: f64) -> CalibrationCase {
        CalibrationCase {
            estimate,
            interval: (lo, hi),
            naive,
            truth,
        }
    }

    #[test]
    fn the_needed_factor_just_covers_the_truth() {
        let c = case(10.0, 8.0, 13.0, 5.0, 2.0);
        let b = c.needed();
        // d = 8 below, h = 2: b = √(64 − 4) / 5.
        assert!((b - 60f64.sqrt() / 5.0).abs() < 1e-12);
        let (lo, _) = widen(b, c.estimate, c.interval, c.naive);
        assert!((lo - 2.0).abs() < 1e-9);
        // Inside the bootstrap interval: nothing needed; a zero behaviour score cannot help.
        assert_eq!(case(10.0, 8.0, 13.0, 5.0, 12.0).needed(), 0.0);
        assert_eq!(case(10.0, 8.0, 13.0, 0.0, 20.0).needed(), f64::INFINITY);
    }

    #[test]
    fn the_conformal_quantile_covers_the_level_of_the_cases() {
        // Truths at distance 1, 2, …, 40 above an estimate with a zero-width interval.
        let cases: Vec<_> = (1..=40)
            .map(|i| case(10.0, 10.0, 10.0, 1.0, 10.0 + i as f64))
            .collect();
        let f = fit_factor(&cases, 0.9).unwrap();
        // ⌈0.9 · 41⌉ = 37: the 37th smallest need.
        assert_eq!(f.factor, 37.0);
        let covered = cases
            .iter()
            .filter(|c| widen(f.factor, c.estimate, c.interval, c.naive).1 >= c.truth)
            .count();
        assert_eq!(covered, 37);
        assert!(fit_factor(&cases[..MIN_CASES - 1], 0.9).is_none());
        // At 0.99 the quantile would be the 41st of 40 cases: no fit.
        assert!(fit_factor(&cases, 0.99).is_none());
    }
}
