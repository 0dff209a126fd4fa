//! irace's sampling model (López-Ibáñez et al. 2016, §3.2; irace 3.5's `model.R` and
//! `generation.R`): uniform sampling for the first race, then sampling around elite
//! configurations.
//!
//! Every elite owns a model: a probability vector per categorical parameter and, per numeric
//! one, a spread (standard deviation) and the last value the elite's line of ancestors had for it.
//! A new candidate picks a parent elite and samples each active parameter in order:
//! - categorical: from the parent's probability vector;
//! - numeric: around the parent's value or, if the parent does not use the parameter, around the
//!   last value an ancestor had; uniformly if there is none, or if that value lies outside the
//!   parameter's actual domain (a destination of a larger machine). The normal is truncated to
//!   the domain; integers are drawn on [min, max + 1) around value + 0.5 and floored, which gives
//!   every integer its unit cell; reals are rounded to the space's digits. A dependent
//!   parameter's spread is a fraction of its actual domain (irace starts it at 0.5), so it is
//!   zero where the domain is a single value.
//!
//! The first race's elites get fresh models (uniform levels, spread half the domain, last value
//! their own). Before each later iteration j (of N_iter) every elite's model is updated; a new
//! elite starts from a copy of its parent's, with its own values as the last values where it has
//! them. Categorical p ← p·(1 − (j−1)/N_iter), then p[elite's value] += (j−1)/N_iter (unchanged
//! if the elite does not use the parameter); in elitist irace the vector is then normalised,
//! capped at 0.2^(1/N_param) and normalised again, which keeps every level reachable. Numeric
//! spreads shrink as σ ← σ·(1/N_new)^(1/N_param), N_new being the number of candidates sampled
//! this iteration.

use rand_core::RngCore;

use super::random;
use super::space::{Configuration, Domain, Space};

/// The model of one parameter.
#[derive(Clone, Debug, PartialEq)]
enum ParamModel {
    /// Probability of each level.
    Categorical(Vec<f64>),
    /// Standard deviation of the truncated normal (for a dependent parameter, as a fraction of
    /// its actual domain) and the last value the line of elites had.
    Numeric { spread: f64, last: Option<f64> },
}

/// The sampling model an elite owns.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    params: Vec<ParamModel>,
}

/// Spread a numeric parameter starts with: half its domain, as in irace; half of whatever the
/// actual domain is for a dependent one.
fn initial_spread(space: &Space, index: usize) -> f64 {
    if space.is_dependent(index) {
        0.5
    } else {
        space.domain(index).width() / 2.0
    }
}

impl Model {
    /// The model a first-race elite gets (irace's `initialiseModel`): uniform levels, spread half
    /// the domain, its own values as the last values.
    pub fn initial(space: &Space, elite: &Configuration) -> Model {
        let params = (0..space.len())
            .map(|i| match space.domain(i) {
                Domain::Categorical { levels } => {
                    ParamModel::Categorical(vec![1.0 / levels as f64; levels as usize])
                }
                _ => ParamModel::Numeric {
                    spread: initial_spread(space, i),
                    last: elite.get(i),
                },
            })
            .collect();
        Model { params }
    }

    /// The model a new elite starts from: a copy of its parent's, with the elite's own values as
    /// the last values where it has them (irace's `updateModel` for an elite without a model).
    pub fn inherit(&self, child: &Configuration) -> Model {
        let mut model = self.clone();
        for (index, m) in model.params.iter_mut().enumerate() {
            if let (ParamModel::Numeric { last, .. }, Some(v)) = (m, child.get(index)) {
                *last = Some(v);
            }
        }
        model
    }

    /// irace's update of an elite's model before iteration `iteration` (1-based) of
    /// `iterations`, with `new_candidates` to be sampled.
    pub fn update(
        &mut self,
        elite: &Configuration,
        iteration: usize,
        iterations: usize,
        new_candidates: usize,
        elitist: bool,
    ) {
        let n_param = self.params.len() as f64;
        let shift = (iteration as f64 - 1.0) / iterations as f64;
        let shrink = (1.0 / new_candidates.max(1) as f64).powf(1.0 / n_param);
        let cap = 0.2f64.powf(1.0 / n_param);
        for (index, model) in self.params.iter_mut().enumerate() {
            match model {
                ParamModel::Categorical(p) => {
                    let Some(value) = elite.get(index) else {
                        continue;
                    };
                    p.iter_mut().for_each(|x| *x *= 1.0 - shift);
                    p[value as usize] += shift;
                    if elitist {
                        normalise(p);
                        p.iter_mut().for_each(|x| *x = x.min(cap));
                    }
                    normalise(p);
                }
                ParamModel::Numeric { spread, .. } => *spread *= shrink,
            }
        }
    }

    /// irace's soft restart of a model whose configuration has converged onto another one:
    /// levels flattened towards the most likely one, spreads widened (at most back to what they
    /// were after the first update).
    pub fn restart(&mut self, space: &Space, new_candidates: usize) {
        let n_param = self.params.len() as f64;
        let n = new_candidates.max(1) as f64;
        for (index, model) in self.params.iter_mut().enumerate() {
            match model {
                ParamModel::Categorical(p) => {
                    let max = p.iter().cloned().fold(0.0, f64::max);
                    p.iter_mut().for_each(|x| *x = 0.9 * *x + 0.1 * max);
                    normalise(p);
                }
                ParamModel::Numeric { spread, .. } => {
                    let first = initial_spread(space, index) * (1.0 / n).powf(1.0 / n_param);
                    *spread = (*spread * n.powf(2.0 / n_param)).min(first);
                }
            }
        }
    }

    /// The spread of parameter `index` as stored (a fraction of the domain for a dependent
    /// parameter), `None` for a categorical one.
    pub fn spread(&self, index: usize) -> Option<f64> {
        match self.params.get(index)? {
            ParamModel::Numeric { spread, .. } => Some(*spread),
            ParamModel::Categorical(_) => None,
        }
    }

    /// The last value of numeric parameter `index` in the elite's line, if any.
    pub fn last(&self, index: usize) -> Option<f64> {
        match self.params.get(index)? {
            ParamModel::Numeric { last, .. } => *last,
            ParamModel::Categorical(_) => None,
        }
    }

    /// The level probabilities of categorical parameter `index`.
    pub fn levels(&self, index: usize) -> Option<&[f64]> {
        match self.params.get(index)? {
            ParamModel::Categorical(p) => Some(p),
            ParamModel::Numeric { .. } => None,
        }
    }
}

fn normalise(p: &mut [f64]) {
    let sum: f64 = p.iter().sum();
    p.iter_mut().for_each(|x| *x /= sum);
}

/// A value drawn uniformly from a domain (reals rounded to the space's digits).
fn uniform<R: RngCore>(space: &Space, domain: Domain, rng: &mut R) -> f64 {
    match domain {
        Domain::Categorical { levels } => random::below(rng, levels as u64) as f64,
        Domain::Integer { min, max } => random::integer(rng, min, max) as f64,
        Domain::Real { min, max } => space.round(min + (max - min) * random::unit(rng)),
    }
}

/// A configuration drawn uniformly: every active parameter uniform over its domain.
pub fn sample_uniform<R: RngCore>(space: &Space, rng: &mut R) -> Configuration {
    let mut c = Configuration::empty(space.len());
    for index in 0..space.len() {
        if space.is_active(index, &c) {
            let v = uniform(space, space.domain_in(index, &c), rng);
            c.set(index, Some(v));
        }
    }
    c
}

/// A configuration drawn from the model of `parent` (irace's `sampleModel`).
pub fn sample_near<R: RngCore>(
    space: &Space,
    parent: &Configuration,
    model: &Model,
    rng: &mut R,
) -> Configuration {
    sample_mutant(space, parent, model, 1.0, rng)
}

/// A configuration that keeps each of `parent`'s values with probability 1 − `rate` and draws
/// the others from the parent's model as [`sample_near`] does (not irace: a mutation operator on
/// top of its model). A value is kept only where the child has the parameter and the value is
/// in the child's domain (a destination of a smaller child is drawn). Parameters the parent
/// lacks (the states a child gains) are always drawn. `rate` 1 is irace's `sampleModel`; it
/// is the share of the parent's parameters resampled, so a low rate explores a parent's
/// neighbourhood instead of the whole space its model still covers.
pub fn sample_mutant<R: RngCore>(
    space: &Space,
    parent: &Configuration,
    model: &Model,
    rate: f64,
    rng: &mut R,
) -> Configuration {
    let mut c = Configuration::empty(space.len());
    for index in 0..space.len() {
        if !space.is_active(index, &c) {
            continue;
        }
        let domain = space.domain_in(index, &c);
        // Drawn only below rate 1, so that irace's sampling spends the stream as irace does.
        let kept = if rate < 1.0 {
            parent
                .get(index)
                .filter(|&v| domain.contains(v))
                .filter(|_| random::unit(rng) >= rate)
        } else {
            None
        };
        let v = match (kept, &model.params[index]) {
            (Some(v), _) => v,
            // A drawn level may be the parent's again: as a model converges on the parent's
            // levels, mutants change mostly numeric values (drawing among the other levels
            // instead designed no better: docs/design.md, "Mutants").
            (None, ParamModel::Categorical(p)) => random::weighted(rng, p) as f64,
            (None, ParamModel::Numeric { spread, last }) => {
                match parent.get(index).or(*last).filter(|&m| domain.contains(m)) {
                    None => uniform(space, domain, rng),
                    Some(mean) => {
                        let sd = if space.is_dependent(index) {
                            spread * domain.width()
                        } else {
                            *spread
                        };
                        normal_around(space, domain, mean, sd, rng)
                    }
                }
            }
        };
        c.set(index, Some(v));
    }
    c
}

/// A value of a numeric domain drawn from a normal around `mean` truncated to the domain
/// (irace's `sample_norm`).
fn normal_around<R: RngCore>(
    space: &Space,
    domain: Domain,
    mean: f64,
    sd: f64,
    rng: &mut R,
) -> f64 {
    match domain {
        Domain::Integer { min, max } => {
            let (low, high) = (min as f64, max as f64);
            let x = random::truncated_normal(rng, mean + 0.5, sd, low, high + 1.0).floor();
            // The upper end itself has probability zero but may come out of rounding.
            x.min(high)
        }
        Domain::Real { min, max } => space.round(random::truncated_normal(rng, mean, sd, min, max)),
        Domain::Categorical { .. } => {
            unreachable!("categorical parameters have categorical models")
        }
    }
}

/// irace's similarity test for soft restarts: the same categorical values (and the same
/// parameters active), numeric values within `threshold` of each other relative to the domain
/// (a dependent parameter's values each relative to their own actual domain).
pub fn similar(space: &Space, a: &Configuration, b: &Configuration, threshold: f64) -> bool {
    (0..space.len()).all(|i| match (space.domain(i), a.get(i), b.get(i)) {
        (_, None, None) => true,
        (_, None, Some(_)) | (_, Some(_), None) => false,
        (Domain::Categorical { .. }, Some(x), Some(y)) => x == y,
        (d, Some(x), Some(y)) => {
            if space.is_dependent(i) {
                let relative = |c: &Configuration, v: f64| match space.domain_in(i, c) {
                    Domain::Integer { min, max } if max > min => {
                        (v - min as f64) / (max - min) as f64
                    }
                    _ => 0.0,
                };
                return (relative(a, x) - relative(b, y)).abs() <= threshold;
            }
            let width = d.width();
            if width > 0.0 {
                (x - y).abs() / width <= threshold
            } else {
                x == y
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::space::{ParamId, SpaceConfig};
    use rand_core::SeedableRng;
    use rand_pcg::Pcg64;

    fn space() -> Space {
        Space::new(SpaceConfig::CHOCOLATE_6S).unwrap()
    }

    fn configuration(space: &Space, text: &str) -> Configuration {
        space
            .configuration(&pfsm_shared::parse(text).unwrap())
            .unwrap()
    }

    /// A model that reproduces `parent` exactly: one-hot levels, zero spreads.
    fn frozen(space: &Space, parent: &Configuration) -> Model {
        let mut model = Model::initial(space, parent);
        for (i, m) in model.params.iter_mut().enumerate() {
            match m {
                ParamModel::Categorical(p) => {
                    if let Some(v) = parent.get(i) {
                        p.iter_mut().for_each(|x| *x = 0.0);
                        p[v as usize] = 1.0;
                    }
                }
                ParamModel::Numeric { spread, .. } => *spread = 0.0,
            }
        }
        model
    }

    #[test]
    fn categorical_update_moves_towards_the_elite() {
        let space = space();
        let mut rng = Pcg64::seed_from_u64(3);
        let elite = sample_uniform(&space, &mut rng);
        let mut model = Model::initial(&space, &elite);
        model.update(&elite, 3, 9, 20, true);
        let b = elite.get(1).unwrap() as usize;
        let p = model.levels(1).expect("S0 is categorical");
        // 1/6 · (1 − 2/9) + 2/9 on the elite's level, normalised (sum stays 1), under the cap.
        let expected = 1.0 / 6.0 * (7.0 / 9.0) + 2.0 / 9.0;
        assert!((p[b] - expected).abs() < 1e-12, "{p:?}");
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let sd = model.spread(0).expect("NumStates is numeric");
        assert!((sd - 2.5 * (1.0f64 / 20.0).powf(1.0 / 199.0)).abs() < 1e-12);
        // A destination's spread is a fraction of its actual domain.
        let n = space
            .index(ParamId::Destination {
                state: 0,
                transition: 0,
            })
            .unwrap();
        let sd = model.spread(n).unwrap();
        assert!((sd - 0.5 * (1.0f64 / 20.0).powf(1.0 / 199.0)).abs() < 1e-12);
    }

    #[test]
    fn samples_near_a_converged_parent_stay_near_it() {
        let space = space();
        let mut rng = Pcg64::seed_from_u64(4);
        let parent = sample_uniform(&space, &mut rng);
        let mut model = Model::initial(&space, &parent);
        for j in 2..200 {
            model.update(&parent, j.min(9), 9, 1_000_000_000, false);
        }
        let same = (0..200)
            .filter(|_| sample_near(&space, &parent, &model, &mut rng) == parent)
            .count();
        assert!(same > 150, "{same} of 200 identical to the parent");
        assert!(similar(&space, &parent, &parent, 0.01));
    }

    #[test]
    fn a_parameter_the_parent_lacks_is_sampled_around_an_ancestors_last_value() {
        let space = space();
        let rwm = space.index(ParamId::Rwm { state: 0 }).unwrap();
        let ancestor = configuration(&space, "--nstates 1 --s0 0 --rwm0 50");
        let elite = configuration(&space, "--nstates 1 --s0 1");
        let model = frozen(&space, &ancestor).inherit(&elite);
        assert_eq!(model.last(rwm), Some(50.0));
        // The elite is a phototaxis machine; its model (frozen on exploration) brings RWM back.
        for _ in 0..100 {
            let c = sample_near(&space, &elite, &model, &mut Pcg64::seed_from_u64(9));
            assert_eq!(c.get(rwm), Some(50.0));
        }
        // Without an ancestor's value the parameter is uniform.
        let mut rng = Pcg64::seed_from_u64(10);
        let orphan = frozen(&space, &ancestor);
        let mut orphan_model = orphan.clone();
        if let ParamModel::Numeric { last, .. } = &mut orphan_model.params[rwm] {
            *last = None;
        }
        let values: std::collections::BTreeSet<i64> = (0..200)
            .map(|_| {
                sample_near(&space, &elite, &orphan_model, &mut rng)
                    .get(rwm)
                    .unwrap() as i64
            })
            .collect();
        assert!(values.len() > 50, "{values:?}");
    }

    #[test]
    fn a_destination_spread_scales_with_the_childs_domain() {
        let space = space();
        let n = space
            .index(ParamId::Destination {
                state: 0,
                transition: 0,
            })
            .unwrap();
        let parent = configuration(
            &space,
            "--nstates 6 --s0 1 --n0 1 --n0x0 2 --c0x0 5 --p0x0 0.5 --s1 1 --n1 1 --n1x0 0 \
             --c1x0 5 --p1x0 0.5 --s2 1 --n2 1 --n2x0 0 --c2x0 5 --p2x0 0.5 --s3 1 --n3 1 \
             --n3x0 0 --c3x0 5 --p3x0 0.5 --s4 1 --n4 1 --n4x0 0 --c4x0 5 --p4x0 0.5 --s5 1 \
             --n5 1 --n5x0 0 --c5x0 5 --p5x0 0.5",
        );
        let mut model = frozen(&space, &parent);
        if let ParamModel::Numeric { spread, .. } = &mut model.params[n] {
            *spread = 0.1;
        }
        // σ = 0.1 · (6 − 2) = 0.4: P(floor(N(2.5, 0.4)) = 2) = P(|Z| < 1.25) ≈ 0.789.
        let mut rng = Pcg64::seed_from_u64(11);
        let draws = 20_000;
        let same = (0..draws)
            .filter(|_| sample_near(&space, &parent, &model, &mut rng).get(n) == Some(2.0))
            .count();
        let share = same as f64 / draws as f64;
        assert!((share - 0.789).abs() < 0.015, "{share}");
    }

    #[test]
    fn a_parent_value_outside_the_childs_domain_is_resampled_uniformly() {
        let space = space();
        let n = space
            .index(ParamId::Destination {
                state: 0,
                transition: 0,
            })
            .unwrap();
        // A three-state child of a parent whose first transition went to relative state 3 (as
        // when the parent had more states): the value is outside 0..1.
        let mut values = configuration(
            &space,
            "--nstates 3 --s0 1 --n0 1 --n0x0 1 --c0x0 5 --p0x0 0.5 --s1 1 --n1 1 --n1x0 0 \
             --c1x0 5 --p1x0 0.5 --s2 1 --n2 1 --n2x0 0 --c2x0 5 --p2x0 0.5",
        )
        .values()
        .to_vec();
        values[n] = Some(3.0);
        let parent = Configuration::from_values(values);
        let model = frozen(&space, &parent);
        let mut rng = Pcg64::seed_from_u64(12);
        let ones = (0..4_000)
            .filter(|_| sample_near(&space, &parent, &model, &mut rng).get(n) == Some(1.0))
            .count();
        assert!((1_800..2_200).contains(&ones), "{ones} of 4000");
    }

    #[test]
    fn a_mutant_keeps_each_parent_value_with_probability_one_minus_the_rate() {
        let space = space();
        let parent = configuration(
            &space,
            "--nstates 3 --s0 0 --rwm0 50 --n0 2 --n0x0 1 --c0x0 0 --p0x0 0.5 --n0x1 0 \
             --c0x1 4 --p0x1 3 --w0x1 7.5 --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.25 --s2 4 \
             --att2 2.5 --n2 1 --n2x0 1 --c2x0 5 --p2x0 0.75",
        );
        // An initial model is far from the parent: a drawn value rarely equals the kept one.
        let model = Model::initial(&space, &parent);
        let mut rng = Pcg64::seed_from_u64(13);
        let draws = 4_000;
        let rate = 0.1;
        let (mut states_kept, mut kept, mut had) = (0, 0, 0);
        for _ in 0..draws {
            let c = sample_mutant(&space, &parent, &model, rate, &mut rng);
            if c.get(0) == parent.get(0) {
                states_kept += 1;
            }
            // Every value the child has is valid where it is.
            for i in 0..space.len() {
                assert_eq!(c.get(i).is_some(), space.is_active(i, &c), "parameter {i}");
                if let Some(v) = c.get(i) {
                    assert!(space.domain_in(i, &c).contains(v), "parameter {i} = {v}");
                }
            }
            // Among the children that kept the parent's size, the share of parameters kept.
            if c.get(0) == parent.get(0) {
                for i in 1..space.len() {
                    if let (Some(a), Some(b)) = (c.get(i), parent.get(i)) {
                        had += 1;
                        kept += usize::from(a == b);
                    }
                }
            }
        }
        // NumStates: kept with 0.9, plus 0.1 × P(a uniform-ish draw of 3) ≈ 0.9 + 0.1/6.
        let share = states_kept as f64 / draws as f64;
        assert!((share - 0.917).abs() < 0.02, "NumStates kept in {share}");
        let share = kept as f64 / had as f64;
        assert!((0.9..0.96).contains(&share), "parameters kept: {share}");
        // Rate 1 is irace's sampling, draw for draw.
        let (mut a, mut b) = (Pcg64::seed_from_u64(14), Pcg64::seed_from_u64(14));
        for _ in 0..50 {
            assert_eq!(
                sample_mutant(&space, &parent, &model, 1.0, &mut a),
                sample_near(&space, &parent, &model, &mut b)
            );
        }
    }
}
