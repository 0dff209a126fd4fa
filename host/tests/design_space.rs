//! The sampler only produces valid Chocolate-6S machines, and every part of the grammar is reached.

use pfsm_host::design::model::{sample_near, sample_uniform, Model};
use pfsm_host::design::{Configuration, Domain, ParamId, Space, SpaceConfig, SpaceError};
use pfsm_shared::{parse, Machine};
use rand_core::{RngCore, SeedableRng};
use rand_pcg::Pcg64;

/// Counts of what the samples covered.
#[derive(Default)]
struct Coverage {
    behaviours: [usize; 6],
    conditions: [usize; 6],
    states: [usize; 7],
    transitions: [usize; 5],
    destinations: [usize; 6],
}

impl Coverage {
    fn add(&mut self, m: &Machine) {
        self.states[m.len()] += 1;
        for s in m.states() {
            self.behaviours[s.behaviour.id() as usize] += 1;
            self.transitions[s.transitions.len()] += 1;
            for t in &s.transitions {
                self.conditions[t.condition.id() as usize] += 1;
                self.destinations[t.destination as usize] += 1;
            }
        }
    }
}

/// Checks one sample: a valid machine, the printed string parses back to it, the configuration
/// round-trips, and reals lie on the two-decimal grid.
fn check(space: &Space, c: &Configuration, coverage: &mut Coverage) {
    let m = space.machine(c).expect("sampled configurations are valid");
    assert_eq!(Machine::new(m.states()).as_ref(), Ok(&m));
    let text = m.to_string();
    assert_eq!(parse(&text).as_ref(), Ok(&m), "{text}");
    assert_eq!(space.configuration(&m).as_ref(), Ok(c), "{text}");
    for (i, v) in c.values().iter().enumerate() {
        if let (Domain::Real { .. }, Some(v)) = (space.domain(i), v) {
            let cents = v * 100.0;
            assert!(
                (cents - cents.round()).abs() < 1e-9,
                "{} = {v}",
                space.params()[i]
            );
        }
    }
    if m.len() > 1 {
        assert!(m.states().iter().all(|s| !s.transitions.is_empty()));
    }
    coverage.add(&m);
}

#[test]
fn hundred_thousand_samples_are_valid_and_cover_the_grammar() {
    let space = Space::new(SpaceConfig::CHOCOLATE_6S).unwrap();
    let mut rng = Pcg64::seed_from_u64(20_240_601);
    let mut coverage = Coverage::default();
    // Half uniform (the first iteration), half around elites whose models have been updated as
    // in later iterations (parameters the parent lacks, dependent destination domains).
    let parents: Vec<Configuration> = (0..20).map(|_| sample_uniform(&space, &mut rng)).collect();
    let mut models: Vec<Model> = parents.iter().map(|p| Model::initial(&space, p)).collect();
    for _ in 0..50_000 {
        let c = sample_uniform(&space, &mut rng);
        check(&space, &c, &mut coverage);
    }
    for round in 0..50 {
        for (p, m) in parents.iter().zip(&mut models) {
            m.update(p, 2 + round % 8, 9, 40, true);
        }
        for _ in 0..1_000 {
            let k = (rng.next_u64() % parents.len() as u64) as usize;
            let c = sample_near(&space, &parents[k], &models[k], &mut rng);
            check(&space, &c, &mut coverage);
        }
    }
    for (id, n) in coverage.behaviours.iter().enumerate() {
        assert!(*n > 1_000, "behaviour {id} sampled {n} times");
    }
    for (id, n) in coverage.conditions.iter().enumerate() {
        assert!(*n > 1_000, "condition {id} sampled {n} times");
    }
    for (n, count) in coverage.states.iter().enumerate().skip(1) {
        assert!(*count > 1_000, "{n} states sampled {count} times");
    }
    for (k, count) in coverage.transitions.iter().enumerate().skip(1) {
        assert!(*count > 1_000, "{k} transitions sampled {count} times");
    }
    for (d, count) in coverage.destinations.iter().enumerate() {
        assert!(*count > 1_000, "destination {d} sampled {count} times");
    }
    // One-state machines have no transitions at all.
    assert_eq!(coverage.states[0], 0);
}

#[test]
fn real_automode_machines_are_in_the_space() {
    let space = Space::new(SpaceConfig::CHOCOLATE_6S).unwrap();
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/automode-fsms");
    let mut checked = 0;
    for entry in std::fs::read_dir(dir).expect("data/automode-fsms exists") {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "txt") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        for line in text.lines().filter(|l| !l.trim().is_empty()) {
            let m = parse(line).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            match space.configuration(&m) {
                Ok(c) => {
                    assert_eq!(space.machine(&c).as_ref(), Ok(&m), "{}", path.display());
                    checked += 1;
                }
                // AutoMoDe writes one-state machines and states without transitions, which
                // the irace grammar cannot produce; nothing else may be rejected.
                Err(SpaceError::NoTransitions { .. }) => {}
                Err(e) => panic!("{}: {e}", path.display()),
            }
        }
    }
    assert!(checked > 0, "no machine read from {dir}");
}

#[test]
fn malformed_configurations_are_reported() {
    let space = Space::new(SpaceConfig::CHOCOLATE_6S).unwrap();
    let mut rng = Pcg64::seed_from_u64(5);
    let good = sample_uniform(&space, &mut rng);

    let short = Configuration::from_values(vec![Some(1.0)]);
    assert_eq!(
        space.machine(&short),
        Err(SpaceError::WrongLength {
            expected: 199,
            found: 1
        })
    );

    let mut values = good.values().to_vec();
    values[0] = Some(7.0);
    assert_eq!(
        space.machine(&Configuration::from_values(values)),
        Err(SpaceError::OutOfDomain {
            param: ParamId::States,
            value: 7.0
        })
    );

    // A value for a parameter the configuration does not use.
    let mut values = vec![None; space.len()];
    values[0] = Some(1.0);
    values[space.index(ParamId::Behaviour { state: 0 }).unwrap()] = Some(1.0);
    values[space.index(ParamId::Rwm { state: 0 }).unwrap()] = Some(10.0);
    assert_eq!(
        space.machine(&Configuration::from_values(values)),
        Err(SpaceError::InactiveValue {
            param: ParamId::Rwm { state: 0 },
            value: 10.0
        })
    );
}
