//! The analyzer port on the ten canonical ARGoS runs prints the script's table
//! (`data/automode-traces/README.md`) to its printed digits, from the text and from the
//! imported dumps.

use std::path::{Path, PathBuf};

use pfsm_host::analyzer::{parameter_change, state_removal, AnalyzerEstimate, History};
use pfsm_host::import::automode;
use pfsm_shared::Machine;

const CANONICAL: &str = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12";

fn traces() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/automode-traces");
    (1..=10)
        .map(|s| dir.join(format!("canonical_seed{s}.txt.gz")))
        .collect()
}

fn logs() -> Vec<automode::Log> {
    traces()
        .iter()
        .map(|p| automode::parse(p, &automode::read_text(p).unwrap()).unwrap())
        .collect()
}

fn machine(text: &str) -> Machine {
    pfsm_shared::parse(text).unwrap()
}

/// Python's `round(x, 3)` as printed, padded to 3 decimals as the README's table is.
fn printed(x: f64) -> String {
    format!("{x:.3}")
}

fn row(e: &AnalyzerEstimate) -> [String; 5] {
    [e.original, e.wis, e.ois, e.pwis, e.pois].map(printed)
}

fn p0x0_074() -> Machine {
    machine(&CANONICAL.replace("--p0x0 0.54", "--p0x0 0.74"))
}

#[test]
fn parameter_change_prints_the_scripts_numbers() {
    let history = History::from_logs(&logs(), 2);
    assert_eq!(history.episodes(), 200);
    let e = parameter_change(&history, &machine(CANONICAL), &p0x0_074()).unwrap();
    assert_eq!(row(&e), ["25.300", "26.347", "41.329", "25.380", "39.812"]);
    let round4 = |v: &[f64]| v.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>();
    assert_eq!(round4(&e.values), ["1.2650", "1.0462"]);
    assert_eq!(round4(&e.proportional_values), ["1.1529", "0.1121"]);
}

#[test]
fn state_removal_prints_the_scripts_numbers() {
    let history = History::from_logs(&logs(), 2);
    let e = state_removal(&history, &machine(CANONICAL), 1).unwrap();
    assert_eq!(row(&e), ["25.300", "25.978", "9247.656", "21.025", "7484.473"]);
}

#[test]
fn the_imported_dumps_give_the_same_numbers() {
    let m = machine(CANONICAL);
    let dir = std::env::temp_dir().join(format!("pfsm-analyzer-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut runs = Vec::new();
    for log in logs() {
        for r in log.check(&m).unwrap() {
            runs.push(pfsm_host::import::ImportedRun {
                source: log.path.clone(),
                score: r.score,
                seed: r.seed,
                robots: r.robots,
            });
        }
    }
    let how = pfsm_host::import::Provenance {
        format: "automode",
        mission: "foraging".into(),
        control_period_ms: 100,
    };
    pfsm_host::import::write(&dir, &m, &runs, &how).unwrap();
    let files = pfsm_host::dump::expand(&[dir.clone()]).unwrap();
    let data = pfsm_host::episode::load(&files).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let history = History::from_dataset(&data);
    assert_eq!(history, History::from_logs(&logs(), 2));
    let e = parameter_change(&history, &m, &p0x0_074()).unwrap();
    assert_eq!(row(&e), ["25.300", "26.347", "41.329", "25.380", "39.812"]);
    let e = state_removal(&history, &m, 1).unwrap();
    assert_eq!(row(&e), ["25.300", "25.978", "9247.656", "21.025", "7484.473"]);
}
