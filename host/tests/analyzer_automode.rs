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
    assert_eq!(
        row(&e),
        ["25.300", "25.978", "9247.656", "21.025", "7484.473"]
    );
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
    let files = pfsm_host::dump::expand(std::slice::from_ref(&dir)).unwrap();
    let data = pfsm_host::episode::load(&files).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let history = History::from_dataset(&data);
    assert_eq!(history, History::from_logs(&logs(), 2));
    let e = parameter_change(&history, &m, &p0x0_074()).unwrap();
    assert_eq!(row(&e), ["25.300", "26.347", "41.329", "25.380", "39.812"]);
    let e = state_removal(&history, &m, 1).unwrap();
    assert_eq!(
        row(&e),
        ["25.300", "25.978", "9247.656", "21.025", "7484.473"]
    );
}

/// A number as the script printed it (gmpy2 prints 17 digits).
fn printed_by_script(text: &str) -> f64 {
    text.parse().unwrap()
}

/// A three-state machine whose removals deactivate transitions and search indirect paths.
const THREE: &str = "--nstates 3 --s0 0 --rwm0 5 --n0 2 --n0x0 0 --c0x0 0 --p0x0 0.5 --n0x1 1 --c0x1 5 --p0x1 0.05 --s1 2 --n1 2 --n1x0 0 --c1x0 2 --p1x0 0.3 --n1x1 1 --c1x1 1 --p1x1 0.2 --s2 1 --n2 1 --n2x0 0 --c2x0 5 --p2x0 0.1";

/// `host/tests/data/automode-three-states.log.gz`: three runs of [`THREE`] (10 robots, 1200
/// steps, `pfsm simulate --runs 3 --seed 11 --robots 10 --length 1200steps`) written in
/// AutoMoDe's text format (`--a 1`, `<p>` = β) as an analyzer log file. The expected numbers are
/// what the original script (commit 1875adb, Python 3, gmpy2 2.3) prints for `-ds 0`, `-ds 1`,
/// `-ds 2` and `-pa` with p0x1 0.05 → 0.15 and p1x0 0.3 → 0.6: rounded to 3 decimals, so equal
/// to the printed float exactly.
#[test]
fn other_machines_give_the_scripts_numbers_too() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/automode-three-states.log.gz");
    let log = automode::parse(&path, &automode::read_text(&path).unwrap()).unwrap();
    let m = machine(THREE);
    assert_eq!(log.machine.as_ref().map(|(m, _)| m), Some(&m));
    let history = History::from_logs(std::slice::from_ref(&log), 3);
    assert_eq!(history.episodes(), 30);
    let round3 = |x: f64| (x * 1000.0).round() / 1000.0;
    let check = |e: &AnalyzerEstimate, expected: [f64; 5], useful: usize| {
        let got = [e.original, e.wis, e.ois, e.pwis, e.pois];
        for (g, x) in got.iter().zip(expected) {
            let g = if x.abs() < 1e6 { round3(*g) } else { *g };
            assert!(
                g == x || (g - x).abs() <= 1e-15 * x.abs(),
                "{got:?} vs {expected:?}"
            );
        }
        assert_eq!(e.useful, useful);
    };
    let scripts = [
        (
            [6.667, 3.0, 8.800491069305454e97, 2.18, 6.394869578763454e97],
            10,
        ),
        ([6.667, 6.614, 3.521, 6.555, 3.489], 30),
        (
            [6.667, 3.0, 8.80049106930545e97, 3.82, 1.120611255984745e98],
            10,
        ),
    ];
    for (k, (expected, useful)) in scripts.into_iter().enumerate() {
        check(&state_removal(&history, &m, k).unwrap(), expected, useful);
    }
    let target = machine(
        &THREE
            .replace("--p0x1 0.05", "--p0x1 0.15")
            .replace("--p1x0 0.3", "--p1x0 0.6"),
    );
    check(
        &parameter_change(&history, &m, &target).unwrap(),
        [
            6.667,
            6.613,
            printed_by_script("7.7892142585988448e+20"),
            6.003,
            printed_by_script("7.0707327494215801e+20"),
        ],
        30,
    );
}
