//! The landscape `pfsm design` searches is the one the real irace searches through
//! `scripts/irace/`: for configurations of the space, the parameter file's conditions activate the
//! same parameters, its destinations have the same domains, and the command line irace would hand
//! the target runner (switches of the parameter file, active parameters in its order) parses to
//! the very machine `pfsm design` simulates (`Space::machine`). The runs themselves agree because
//! both go through `sim_hal::run` with the same mission and seed (the run number only names the
//! dump), which `design_cli` checks against `pfsm simulate`.

use std::collections::BTreeMap;
use std::path::Path;

use pfsm_host::design::model::sample_uniform;
use pfsm_host::design::{Configuration, Domain, Space, SpaceConfig};
use rand_core::SeedableRng;
use rand_pcg::Pcg64;

/// One line of an irace parameter file.
struct Parameter {
    name: String,
    switch: String,
    kind: char,
    /// The domain as written: numbers, or `NumStates-2` for the dependent bound.
    domain: Vec<String>,
    condition: Option<Condition>,
}

/// The three condition forms AutoMoDe's grammar generator writes.
enum Condition {
    Greater(String, f64),
    Equal(String, f64),
    In(String, Vec<f64>),
}

fn parameter_file() -> Vec<Parameter> {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/irace/parameters-chocolate-6s.txt");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|(n, line)| {
            parse_line(line).unwrap_or_else(|| panic!("line {}: cannot read {line:?}", n + 1))
        })
        .collect()
}

fn parse_line(line: &str) -> Option<Parameter> {
    let (definition, condition) = match line.split_once('|') {
        Some((d, c)) => (d, Some(c.trim())),
        None => (line, None),
    };
    let name = definition.split_whitespace().next()?.to_string();
    let quoted: Vec<&str> = definition.split('"').collect();
    let switch = quoted.get(1)?.trim().to_string();
    let rest = definition[definition.find('(')?..].trim();
    let kind = quoted.get(2)?.split_whitespace().next()?.chars().next()?;
    let inner = rest.strip_prefix('(')?.strip_suffix(')')?;
    let domain = inner
        .split(',')
        .map(|v| v.trim().trim_matches('"').replace(' ', ""))
        .collect();
    let condition = match condition {
        Some(c) => Some(parse_condition(c)?),
        None => None,
    };
    Some(Parameter {
        name,
        switch,
        kind,
        domain,
        condition,
    })
}

fn parse_condition(text: &str) -> Option<Condition> {
    let text = text.strip_prefix("as.numeric(")?;
    let (variable, rest) = text.split_once(')')?;
    let rest = rest.trim();
    let variable = variable.to_string();
    if let Some(v) = rest.strip_prefix("==") {
        return Some(Condition::Equal(variable, v.trim().parse().ok()?));
    }
    if let Some(v) = rest.strip_prefix('>') {
        return Some(Condition::Greater(variable, v.trim().parse().ok()?));
    }
    let list = rest
        .strip_prefix("%in%")?
        .trim()
        .strip_prefix("c(")?
        .strip_suffix(')')?;
    let values = list
        .split(',')
        .map(|v| v.trim().parse().ok())
        .collect::<Option<Vec<f64>>>()?;
    Some(Condition::In(variable, values))
}

/// Whether the parameter file activates `p` given the values set so far (NA is false in irace).
fn active(p: &Parameter, values: &BTreeMap<String, f64>) -> bool {
    match &p.condition {
        None => true,
        Some(Condition::Greater(v, k)) => values.get(v).is_some_and(|x| x > k),
        Some(Condition::Equal(v, k)) => values.get(v) == Some(k),
        Some(Condition::In(v, ks)) => values.get(v).is_some_and(|x| ks.contains(x)),
    }
}

/// The upper bound of a domain as written, evaluated on the values so far.
fn bound(text: &str, values: &BTreeMap<String, f64>) -> f64 {
    match text.split_once('-') {
        Some((variable, k)) => values[variable] - k.parse::<f64>().unwrap(),
        None => text.parse().unwrap(),
    }
}

/// irace's command line for `c` (switch and value of every active parameter, file order), checking
/// on the way that the file activates exactly the space's active parameters, with the same domains.
fn command_line(space: &Space, file: &[Parameter], c: &Configuration) -> String {
    let mut values = BTreeMap::new();
    let mut words = Vec::new();
    for (index, p) in file.iter().enumerate() {
        assert_eq!(
            space.params()[index].to_string(),
            p.name,
            "parameter {index}"
        );
        let on = active(p, &values);
        let value = c.get(index);
        assert_eq!(
            on,
            value.is_some(),
            "{} active by the file: {on}, in {c:?}",
            p.name
        );
        let Some(value) = value else { continue };
        let (low, high) = (
            bound(&p.domain[0], &values),
            bound(p.domain.last().unwrap(), &values),
        );
        match (p.kind, space.domain_in(index, c)) {
            ('c', Domain::Categorical { levels }) => {
                assert_eq!(p.domain.len(), levels as usize, "{}", p.name)
            }
            ('i', Domain::Integer { min, max }) => {
                assert_eq!((low, high), (min as f64, max as f64), "{}", p.name)
            }
            ('r', Domain::Real { min, max }) => assert_eq!((low, high), (min, max), "{}", p.name),
            (kind, domain) => panic!("{}: file type {kind}, space domain {domain:?}", p.name),
        }
        values.insert(p.name.clone(), value);
        // R prints integers without a decimal point and reals with the digits they have.
        words.push(format!("{} {value}", p.switch));
    }
    words.join(" ")
}

#[test]
fn irace_and_pfsm_design_search_the_same_machines() {
    let space = Space::new(SpaceConfig::CHOCOLATE_6S).unwrap();
    let file = parameter_file();
    assert_eq!(file.len(), space.len());
    let mut rng = Pcg64::seed_from_u64(18);
    let mut states = [0usize; 7];
    for _ in 0..5_000 {
        let c = sample_uniform(&space, &mut rng);
        let line = command_line(&space, &file, &c);
        let machine = pfsm_shared::parse(&line).unwrap_or_else(|e| panic!("{line}: {e}"));
        assert_eq!(machine, space.machine(&c).unwrap(), "{line}");
        states[machine.states().len()] += 1;
    }
    // Every machine size was seen, so every destination domain was exercised.
    assert!(states[1..].iter().all(|&n| n > 500), "{states:?}");
}
