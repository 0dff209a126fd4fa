//! The analyzer's model of a machine (`AutoMoDeStateParser.py`): transitions keep AutoMoDe's
//! relative destinations, a removal renumbers states but keeps the removed one in the list, and
//! the probability of reaching a state carries the script's recursion guard from call to call.

use pfsm_shared::{Condition, Machine};

/// One transition as the script holds it.
#[derive(Clone, Debug, PartialEq)]
struct Transition {
    /// AutoMoDe's relative destination: the index among the other states.
    destination: usize,
    /// Condition type 0..5.
    kind: u8,
    /// `--p`: β, or ξ (not truncated) for the neighbour-count conditions.
    p: f64,
    /// `--w`: η, 0 where not written.
    w: f64,
    /// False once the transition leads to a removed state.
    active: bool,
}

#[derive(Clone, Debug, PartialEq)]
struct State {
    original_id: usize,
    /// The id after renumbering for a removal (the removed state keeps its own).
    id: usize,
    transitions: Vec<Transition>,
    /// The recursion guard: set while searching indirect paths, and left set; the next call on
    /// this state returns 0 and clears it.
    looping: bool,
}

/// A reach probability the script could not compute (it would stop with an `IndexError`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OutOfRange {
    pub state: usize,
}

/// The analyzer's machine.
#[derive(Clone, Debug, PartialEq)]
pub struct AnalyzerMachine {
    states: Vec<State>,
    /// Length of the script's `states_mapping`: the original number of states − 1.
    mapping: usize,
}

impl AnalyzerMachine {
    pub fn new(machine: &Machine) -> AnalyzerMachine {
        let states = machine
            .states()
            .iter()
            .enumerate()
            .map(|(i, s)| State {
                original_id: i,
                id: i,
                looping: false,
                transitions: s
                    .transitions
                    .iter()
                    .map(|t| {
                        let d = t.destination as usize;
                        let (p, w) = match t.condition {
                            Condition::BlackFloor { beta }
                            | Condition::GrayFloor { beta }
                            | Condition::WhiteFloor { beta }
                            | Condition::FixedProbability { beta } => (beta, 0.0),
                            Condition::NeighborsCount { xi, eta }
                            | Condition::InvertedNeighborsCount { xi, eta } => (xi, eta),
                        };
                        Transition {
                            destination: if d < i { d } else { d - 1 },
                            kind: t.condition.id(),
                            p,
                            w,
                            active: true,
                        }
                    })
                    .collect(),
            })
            .collect::<Vec<_>>();
        AnalyzerMachine {
            mapping: states.len().saturating_sub(1),
            states,
        }
    }

    pub fn len(&self) -> usize {
        self.states.len()
    }

    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// The script's machine for `-ds removed`: the other states renumbered in order, their
    /// transitions to the removed state deactivated (compared with the renumbered id, as the
    /// script does); the removed state stays in the list, untouched.
    pub fn without(&self, removed: usize) -> AnalyzerMachine {
        let mut m = self.clone();
        let mut next = 0;
        for (i, s) in m.states.iter_mut().enumerate() {
            if i != removed {
                s.id = next;
                next += 1;
            }
        }
        for (i, s) in m.states.iter_mut().enumerate() {
            if i == removed {
                continue;
            }
            let target = if removed > s.id { removed - 1 } else { removed };
            for t in &mut s.transitions {
                if t.destination == target {
                    t.active = false;
                }
            }
        }
        m
    }

    /// Whether transition `k` of `state` is still active (`false` for an index the state lacks,
    /// where the script would stop).
    pub fn is_active(&self, state: usize, k: usize) -> bool {
        self.states
            .get(state)
            .and_then(|s| s.transitions.get(k))
            .is_some_and(|t| t.active)
    }

    /// `get_transition_probability`: the condition's probability for the logged inputs (a
    /// negative ground value stands for "not logged").
    fn transition_probability(&self, state: usize, k: usize, neighbours: f64, ground: f64) -> f64 {
        let t = &self.states[state].transitions[k];
        let (black, white) = (0.1, 0.95);
        match t.kind {
            0 if ground >= black || ground < 0.0 => 0.0,
            1 if ground >= white || ground < black || ground < 0.0 => 0.0,
            2 if ground < white || ground < 0.0 => 0.0,
            3 => 1.0 / (1.0 + (t.w * (t.p - neighbours)).exp()),
            4 => 1.0 - 1.0 / (1.0 + (t.w * (t.p - neighbours)).exp()),
            _ => t.p,
        }
    }

    /// `prob_of_reaching_state`: from `from` (a list index) to `target` (an original state
    /// index) with the inputs of the step: 1/K to itself, Σ P_k / K over the active
    /// transitions whose relative destination is the target's, and, where that is 0, the best
    /// indirect path found by the script's recursion (with its guard and its use of the last
    /// transition's destination). K = active transitions (1 if none).
    pub fn reach(
        &mut self,
        from: usize,
        target: usize,
        neighbours: f64,
        ground: f64,
    ) -> Result<f64, OutOfRange> {
        let Some(state) = self.states.get_mut(from) else {
            return Err(OutOfRange { state: from });
        };
        if state.looping {
            state.looping = false;
            return Ok(0.0);
        }
        let active: Vec<usize> = (0..state.transitions.len())
            .filter(|&k| state.transitions[k].active)
            .collect();
        let num = if active.is_empty() {
            1.0
        } else {
            active.len() as f64
        };
        if state.original_id == target {
            return Ok(1.0 / num);
        }
        let id = state.id;
        let mut smap = 0;
        for st in 0..self.mapping {
            if st == target {
                break;
            } else if st != id {
                smap += 1;
            }
        }
        let mut prob = 0.0;
        let mut last_destination = 0;
        for &k in &active {
            let destination = self.states[from].transitions[k].destination;
            last_destination = destination;
            if destination == smap {
                prob += self.transition_probability(from, k, neighbours, ground) / num;
            }
        }
        if prob == 0.0 {
            for &k in &active {
                let mut next = self.states[from].transitions[k].destination;
                if next >= id {
                    next = last_destination + 1;
                }
                self.states[from].looping = true;
                let Some(looping) = self.states.get(next).map(|s| s.looping) else {
                    return Err(OutOfRange { state: next });
                };
                if !looping {
                    let mut nprob = self.reach(next, target, neighbours, ground)?;
                    nprob *= self.transition_probability(from, k, neighbours, ground) / num;
                    if nprob > prob {
                        prob = nprob;
                    }
                }
            }
        }
        Ok(prob)
    }
}
