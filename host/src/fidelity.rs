//! Fidelity against ARGoS3: the same machines' mean scores in this simulator and in ARGoS3 with
//! AutoMoDe, compared by Pearson's r over the machines and, per machine, by how many of ARGoS's
//! own standard deviations the two means lie apart (`docs/simulator.md`).

use std::fmt;
use std::path::{Path, PathBuf};

use pfsm_shared::trace::MissionKind;
use pfsm_shared::{parse, Machine};

/// One machine of a reference table: its name, ARGoS's mean and sample standard deviation.
#[derive(Clone, Debug, PartialEq)]
pub struct Reference {
    pub name: String,
    pub mission: MissionKind,
    pub argos_mean: f64,
    pub argos_sd: f64,
    pub machine: Machine,
}

/// What is wrong with a reference table, and where.
#[derive(Debug, thiserror::Error)]
pub enum ReferenceError {
    #[error("cannot read {}: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: the header line has no `{column}` column", path.display())]
    MissingColumn { path: PathBuf, column: &'static str },
    #[error("{}:{line}: {what}", path.display())]
    Line {
        path: PathBuf,
        line: usize,
        what: String,
    },
}

/// Reads a tab-separated reference table: a header naming `name`, `argos_mean`, `argos_sd`,
/// `fsm` and optionally `mission` (rows without it are `default` runs); then one machine per line.
pub fn read_references(
    path: &Path,
    default: MissionKind,
) -> Result<Vec<Reference>, ReferenceError> {
    let text = std::fs::read_to_string(path).map_err(|source| ReferenceError::Read {
        path: path.to_owned(),
        source,
    })?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .map_or(Vec::new(), |(_, l)| l.split('\t').collect());
    let column = |column: &'static str| {
        header
            .iter()
            .position(|h| h.trim() == column)
            .ok_or_else(|| ReferenceError::MissingColumn {
                path: path.to_owned(),
                column,
            })
    };
    let (name, mean, sd, fsm) = (
        column("name")?,
        column("argos_mean")?,
        column("argos_sd")?,
        column("fsm")?,
    );
    let mission = column("mission").ok();
    let mut out = Vec::new();
    for (i, line) in lines {
        let fields: Vec<&str> = line.split('\t').collect();
        let bad = |what: String| ReferenceError::Line {
            path: path.to_owned(),
            line: i + 1,
            what,
        };
        let field = |k: usize| {
            fields.get(k).copied().ok_or_else(|| {
                bad(format!(
                    "{} fields, expected {}",
                    fields.len(),
                    header.len()
                ))
            })
        };
        let number = |k: usize| -> Result<f64, ReferenceError> {
            let text = field(k)?;
            text.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(format!("`{}` is not a number (column {})", text, header[k])))
        };
        let kind = match mission {
            Some(k) => {
                let text = field(k)?;
                MissionKind::from_name(text.trim())
                    .ok_or_else(|| bad(format!("unknown mission `{text}`")))?
            }
            None => default,
        };
        let machine = parse(field(fsm)?).map_err(|e| bad(format!("invalid machine: {e}")))?;
        let argos_sd = number(sd)?;
        if argos_sd < 0.0 {
            return Err(bad(format!("standard deviation {argos_sd} is negative")));
        }
        out.push(Reference {
            name: field(name)?.trim().to_owned(),
            mission: kind,
            argos_mean: number(mean)?,
            argos_sd,
            machine,
        });
    }
    Ok(out)
}

/// One machine compared.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Compared {
    pub name: String,
    pub argos_mean: f64,
    pub argos_sd: f64,
    pub mean: f64,
    pub sd: f64,
    /// |mean − ARGoS mean| / ARGoS sd (`None` where ARGoS's runs all scored the same).
    pub distance: Option<f64>,
}

/// A mission's comparison.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Fidelity {
    pub mission: MissionKind,
    pub runs: u32,
    pub machines: Vec<Compared>,
    /// Pearson's r between the two columns of means (`None` with fewer than two machines or
    /// a constant column).
    pub pearson: Option<f64>,
    /// Mean of the per-machine distances (over the machines that have one).
    pub mean_distance: f64,
}

/// Pearson's correlation of `x` and `y`.
pub fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() || x.len() < 2 {
        return None;
    }
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// Compares `references` with this simulator's scores of the same machines (`scores[i]`: the
/// runs of `references[i]`).
pub fn compare(mission: MissionKind, references: &[Reference], scores: &[Vec<f64>]) -> Fidelity {
    let machines: Vec<Compared> = references
        .iter()
        .zip(scores)
        .map(|(r, s)| {
            let summary = crate::campaign::summarise(s);
            Compared {
                name: r.name.clone(),
                argos_mean: r.argos_mean,
                argos_sd: r.argos_sd,
                mean: summary.mean,
                sd: summary.sd,
                distance: (r.argos_sd > 0.0)
                    .then(|| (summary.mean - r.argos_mean).abs() / r.argos_sd),
            }
        })
        .collect();
    let ours: Vec<f64> = machines.iter().map(|m| m.mean).collect();
    let theirs: Vec<f64> = machines.iter().map(|m| m.argos_mean).collect();
    let distances: Vec<f64> = machines.iter().filter_map(|m| m.distance).collect();
    let mean_distance = distances.iter().sum::<f64>() / distances.len().max(1) as f64;
    Fidelity {
        mission,
        runs: scores.first().map_or(0, |s| s.len() as u32),
        pearson: pearson(&ours, &theirs),
        mean_distance,
        machines,
    }
}

impl fmt::Display for Fidelity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "| {} | ARGoS mean | ARGoS sd | ours mean | ours sd | \\|ours − ARGoS\\| / sd |",
            self.mission
        )?;
        writeln!(f, "|---|---|---|---|---|---|")?;
        for m in &self.machines {
            writeln!(
                f,
                "| {} | {:.1} | {:.1} | {:.1} | {:.1} | {} |",
                m.name,
                m.argos_mean,
                m.argos_sd,
                m.mean,
                m.sd,
                m.distance.map_or("–".into(), |d| format!("{d:.2}"))
            )?;
        }
        writeln!(
            f,
            "\nPearson r = {}, mean |ours − ARGoS| / sd = {:.2} ({} machines, {} runs each)",
            self.pearson.map_or("–".into(), |r| format!("{r:.3}")),
            self.mean_distance,
            self.machines.len(),
            self.runs
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pearson_of_lines_and_noise() {
        assert_eq!(pearson(&[1.0, 2.0, 3.0], &[2.0, 4.0, 6.0]), Some(1.0));
        let r = pearson(&[1.0, 2.0, 3.0], &[-1.0, -2.0, -3.0]).unwrap();
        assert!((r + 1.0).abs() < 1e-12);
        assert_eq!(pearson(&[1.0, 1.0], &[1.0, 2.0]), None);
        // x = (1, 2, 3, 4), y = (1, 3, 2, 4): r = 4 / 5.
        let r = pearson(&[1.0, 2.0, 3.0, 4.0], &[1.0, 3.0, 2.0, 4.0]).unwrap();
        assert!((r - 0.8).abs() < 1e-12, "{r}");
    }

    #[test]
    fn reference_tables_are_read_with_their_errors_located() {
        let dir = std::env::temp_dir().join(format!("pfsm-fidelity-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("good.tsv");
        std::fs::write(
            &good,
            "mission\tname\targos_mean\targos_sd\tfsm\n\
             aggregation\tstop\t1200.0\t1220.5\t--nstates 1 --s0 1\n\
             grid-exploration\tstop\t-590867.2\t7955.8\t--nstates 1 --s0 1\n",
        )
        .unwrap();
        let refs = read_references(&good, MissionKind::Foraging).unwrap();
        assert_eq!(refs.len(), 2);
        assert_eq!(refs[1].mission, MissionKind::GridExploration);
        assert_eq!(refs[1].argos_mean, -590867.2);
        let bad = dir.join("bad.tsv");
        std::fs::write(
            &bad,
            "name\targos_mean\targos_sd\tfsm\nstop\tmany\t1.0\t--nstates 1 --s0 1\n",
        )
        .unwrap();
        let e = read_references(&bad, MissionKind::Foraging)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("bad.tsv:2") && e.contains("`many` is not a number"),
            "{e}"
        );
        std::fs::write(&bad, "name\tfsm\n").unwrap();
        let e = read_references(&bad, MissionKind::Foraging)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no `argos_mean` column"), "{e}");
        std::fs::write(
            &bad,
            "name\targos_mean\targos_sd\tfsm\nx\t1\t1\t--nstates 9\n",
        )
        .unwrap();
        let e = read_references(&bad, MissionKind::Foraging)
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad.tsv:2: invalid machine"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
