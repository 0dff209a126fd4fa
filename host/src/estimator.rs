//! The one vocabulary of estimators: what the command line accepts (`--estimator`), what the
//! estimators compute ([`crate::estimate::evaluate`]) and what the reproduction compares, with
//! their stable names.
//!
//! Two spellings per estimator, neither of which may change (users, scripts and result files
//! depend on them): [`Estimator::name`], lower case, on the command line and in `--json`
//! outputs; [`Estimator::column`], the reproduction's column and table label (`WIS`,
//! `PWIS-paper`, `Model`, ...; `cases.csv` has `<column>_error`, `_lo`, `_hi`).

use std::fmt;
use std::str::FromStr;

use serde::Serialize;

use crate::estimate::Likelihood;
use crate::ope::Weighting;

/// An estimator of a modified machine's swarm score (or, in `pfsm ope`, of a policy's value).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum Estimator {
    /// The behaviour machine's mean score: assumes the change does nothing.
    Naive,
    /// Eq. 5 with ordinary importance-sampling state values (`pfsm ope`: OIS of the episodes).
    Ois,
    /// The paper's eq. 5: mean over states of v_t / v_b, times Ḡ_T (`pfsm ope`: WIS).
    Wis,
    /// Eq. 6 with each state's proportional WIS value normalised over every episode (a
    /// non-visitor adds its whole-episode weight to the denominator and 0 to the numerator):
    /// the target equal to the behaviour gives naive exactly.
    Pwis,
    /// The paper's eq. 6 as written: each state averaged over its own visitors only.
    PwisPaper,
    /// Ordinary importance sampling of whole episodes' per-robot reward.
    EpisodeOis,
    /// Weighted importance sampling of whole episodes.
    EpisodeWis,
    /// Per-decision importance sampling (equals episode OIS with a terminal reward).
    EpisodePdis,
    /// Consistent weighted per-decision importance sampling.
    EpisodeCwpdis,
    /// Per-decision importance sampling of the per-robot, per-step rewards (`pfsm ope`: PDIS).
    Pdis,
    /// Consistent weighted per-decision importance sampling of the per-step rewards (`pfsm
    /// ope`: CWPDIS).
    Cwpdis,
    /// The world model: the target's expected deliveries, calibrated on the behaviour's.
    Model,
    /// Doubly robust (Jiang & Li 2016) with the model's values, centred on the behaviour.
    Dr,
    /// Weighted doubly robust (Thomas & Brunskill 2016), centred on the behaviour.
    Wdr,
    /// The paper's WIS as the original analyzer computes it (its likelihood, [`crate::analyzer`]).
    WisAnalyzer,
    /// The paper's eq. 6 as the original analyzer computes it.
    PwisAnalyzer,
}

impl Estimator {
    /// The estimators [`crate::estimate::evaluate`] computes for one target, in the order of
    /// its `estimates`.
    pub const EVALUATED: [Estimator; 14] = [
        Estimator::Naive,
        Estimator::Ois,
        Estimator::Wis,
        Estimator::Pwis,
        Estimator::PwisPaper,
        Estimator::EpisodeOis,
        Estimator::EpisodeWis,
        Estimator::EpisodePdis,
        Estimator::EpisodeCwpdis,
        Estimator::Pdis,
        Estimator::Cwpdis,
        Estimator::Model,
        Estimator::Dr,
        Estimator::Wdr,
    ];

    /// The estimators the reproduction compares, in the order of its columns: the paper's
    /// three (PWIS both as the paper writes eq. 6 and normalised over every episode), the
    /// original analyzer's WIS and PWIS, OIS, and the model, DR and WDR beyond the paper.
    pub const COMPARED: [Estimator; 10] = [
        Estimator::Naive,
        Estimator::Wis,
        Estimator::Pwis,
        Estimator::PwisPaper,
        Estimator::WisAnalyzer,
        Estimator::PwisAnalyzer,
        Estimator::Ois,
        Estimator::Model,
        Estimator::Dr,
        Estimator::Wdr,
    ];

    /// The compared estimators of the paper (and its analyzer), against which the new ones are
    /// tested.
    pub const PAPER: [Estimator; 7] = [
        Estimator::Naive,
        Estimator::Wis,
        Estimator::Pwis,
        Estimator::PwisPaper,
        Estimator::WisAnalyzer,
        Estimator::PwisAnalyzer,
        Estimator::Ois,
    ];

    /// The compared estimators beyond the paper.
    pub const NEW: [Estimator; 3] = [Estimator::Model, Estimator::Dr, Estimator::Wdr];

    /// Every estimator, in declaration order.
    pub const ALL: [Estimator; 16] = [
        Estimator::Naive,
        Estimator::Ois,
        Estimator::Wis,
        Estimator::Pwis,
        Estimator::PwisPaper,
        Estimator::EpisodeOis,
        Estimator::EpisodeWis,
        Estimator::EpisodePdis,
        Estimator::EpisodeCwpdis,
        Estimator::Pdis,
        Estimator::Cwpdis,
        Estimator::Model,
        Estimator::Dr,
        Estimator::Wdr,
        Estimator::WisAnalyzer,
        Estimator::PwisAnalyzer,
    ];

    /// The estimator `pfsm prune` and `pfsm values` use unless told otherwise: the one the
    /// reproduction found closest to the truth most often (docs/estimators.md).
    pub const BEST: Estimator = Estimator::Model;

    /// The estimators `pfsm ope` computes on generic episodes: one per [`Weighting`].
    pub const WEIGHTED: [Estimator; 4] = [
        Estimator::Ois,
        Estimator::Wis,
        Estimator::Pdis,
        Estimator::Cwpdis,
    ];

    /// The name on the command line and in `--json` outputs.
    pub fn name(self) -> &'static str {
        match self {
            Estimator::Naive => "naive",
            Estimator::Ois => "ois",
            Estimator::Wis => "wis",
            Estimator::Pwis => "pwis",
            Estimator::PwisPaper => "pwis-paper",
            Estimator::EpisodeOis => "episode-ois",
            Estimator::EpisodeWis => "episode-wis",
            Estimator::EpisodePdis => "episode-pdis",
            Estimator::EpisodeCwpdis => "episode-cwpdis",
            Estimator::Pdis => "pdis",
            Estimator::Cwpdis => "cwpdis",
            Estimator::Model => "model",
            Estimator::Dr => "dr",
            Estimator::Wdr => "wdr",
            Estimator::WisAnalyzer => "wis-analyzer",
            Estimator::PwisAnalyzer => "pwis-analyzer",
        }
    }

    /// The label in the reproduction's tables, figures and CSV columns.
    pub fn column(self) -> &'static str {
        match self {
            Estimator::Naive => "Naive",
            Estimator::Ois => "OIS",
            Estimator::Wis => "WIS",
            Estimator::Pwis => "PWIS",
            Estimator::PwisPaper => "PWIS-paper",
            Estimator::EpisodeOis => "episode-OIS",
            Estimator::EpisodeWis => "episode-WIS",
            Estimator::EpisodePdis => "episode-PDIS",
            Estimator::EpisodeCwpdis => "episode-CWPDIS",
            Estimator::Pdis => "PDIS",
            Estimator::Cwpdis => "CWPDIS",
            Estimator::Model => "Model",
            Estimator::Dr => "DR",
            Estimator::Wdr => "WDR",
            Estimator::WisAnalyzer => "WIS-analyzer",
            Estimator::PwisAnalyzer => "PWIS-analyzer",
        }
    }

    /// The names [`FromStr`] accepts, in [`Estimator::ALL`] order (those of [`Estimator::name`]).
    pub const NAMES: [&'static str; 16] = [
        "naive",
        "ois",
        "wis",
        "pwis",
        "pwis-paper",
        "episode-ois",
        "episode-wis",
        "episode-pdis",
        "episode-cwpdis",
        "pdis",
        "cwpdis",
        "model",
        "dr",
        "wdr",
        "wis-analyzer",
        "pwis-analyzer",
    ];

    /// The names of [`Estimator::WEIGHTED`], the estimators `pfsm ope` accepts.
    pub const WEIGHTED_NAMES: [&'static str; 4] = ["ois", "wis", "pdis", "cwpdis"];

    /// The estimator computed and the likelihood it needs: the analyzer's forms are WIS and
    /// the paper's PWIS under [`Likelihood::Analyzer`]; every other estimator is itself, under
    /// whichever likelihood is asked for (`None`).
    pub fn evaluated(self) -> (Estimator, Option<Likelihood>) {
        match self {
            Estimator::WisAnalyzer => (Estimator::Wis, Some(Likelihood::Analyzer)),
            Estimator::PwisAnalyzer => (Estimator::PwisPaper, Some(Likelihood::Analyzer)),
            other => (other, None),
        }
    }

    /// How the importance weights combine in `pfsm ope`'s generic episodes (`None`: the
    /// estimator needs a machine's traces, not bare episodes).
    pub fn weighting(self) -> Option<Weighting> {
        match self {
            Estimator::Ois | Estimator::EpisodeOis => Some(Weighting::Ois),
            Estimator::Wis | Estimator::EpisodeWis => Some(Weighting::Wis),
            Estimator::Pdis | Estimator::EpisodePdis => Some(Weighting::Pdis),
            Estimator::Cwpdis | Estimator::EpisodeCwpdis => Some(Weighting::Cwpdis),
            _ => None,
        }
    }
}

impl fmt::Display for Estimator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A string that names no estimator.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown estimator `{given}` (one of: {})", Estimator::NAMES.join(", "))]
pub struct UnknownEstimator {
    /// The string given.
    pub given: String,
}

impl FromStr for Estimator {
    type Err = UnknownEstimator;

    /// Reads [`Estimator::name`] (exactly, lower case).
    fn from_str(s: &str) -> Result<Estimator, UnknownEstimator> {
        Estimator::ALL
            .into_iter()
            .find(|e| e.name() == s)
            .ok_or_else(|| UnknownEstimator {
                given: s.to_owned(),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_are_distinct() {
        for e in Estimator::ALL {
            assert_eq!(e.name().parse::<Estimator>(), Ok(e));
            assert_eq!(e.to_string(), e.name());
        }
        assert_eq!(Estimator::NAMES, Estimator::ALL.map(Estimator::name));
        assert_eq!(
            Estimator::WEIGHTED_NAMES,
            Estimator::WEIGHTED.map(Estimator::name)
        );
        let mut names = Estimator::NAMES.to_vec();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), Estimator::ALL.len());
        let err = "WIS".parse::<Estimator>().unwrap_err();
        assert!(err.to_string().contains("unknown estimator `WIS`"), "{err}");
        assert!(err.to_string().contains("pwis-paper"), "{err}");
    }

    #[test]
    fn reproduction_columns_are_the_stable_ones() {
        let columns = Estimator::COMPARED.map(Estimator::column);
        assert_eq!(
            columns,
            [
                "Naive",
                "WIS",
                "PWIS",
                "PWIS-paper",
                "WIS-analyzer",
                "PWIS-analyzer",
                "OIS",
                "Model",
                "DR",
                "WDR"
            ]
        );
    }

    #[test]
    fn analyzer_forms_are_evaluated_under_its_likelihood() {
        for e in Estimator::ALL {
            let (base, likelihood) = e.evaluated();
            assert!(Estimator::EVALUATED.contains(&base), "{e}");
            assert_eq!(
                likelihood.is_some(),
                matches!(e, Estimator::WisAnalyzer | Estimator::PwisAnalyzer)
            );
        }
        for e in Estimator::WEIGHTED {
            assert!(e.weighting().is_some(), "{e}");
        }
    }
}
