//! What the behaviour data say about each state: how often it is visited, how long the robots
//! stay, how often each transition fires, and its values V_b and V_bp (the paper's
//! Algorithm 1: first-visit return G_T and proportional return G_T · k_s / T, averaged over the
//! episodes that visit the state).

use super::evidence::Evidence;

/// The behaviour data's account of one state.
#[derive(Clone, Debug, PartialEq)]
pub struct StateValues {
    pub state: u8,
    /// Episodes that visit the state.
    pub episodes: usize,
    /// Steps in the state over all steps of all episodes.
    pub time_share: f64,
    /// V_b(s): mean G_T over the visiting episodes (`None`: never visited).
    pub value: Option<f64>,
    /// V_bp(s): mean G_T · k_s / T over the visiting episodes.
    pub proportional: Option<f64>,
    /// How often each of the state's transitions fired, in the state's order.
    pub fired: Vec<u32>,
    /// Visits: episodes that start in the state, and transitions fired into it.
    pub visits: u64,
    /// Steps in the state over all episodes.
    pub steps: u64,
}

impl StateValues {
    /// Mean steps per visit (`None`: never visited). A machine that switches state nearly every
    /// step shows what its behaviours do only over short visits, and a change that makes the
    /// visits long asks the data about motion they never saw (`docs/reproduce.md`).
    pub fn mean_visit(&self) -> Option<f64> {
        (self.visits > 0).then(|| self.steps as f64 / self.visits as f64)
    }
}

/// Per-state values of the behaviour machine, state 0 first.
pub fn behaviour_values(evidence: &Evidence) -> Vec<StateValues> {
    let total_steps: f64 = evidence.episodes.iter().map(|e| f64::from(e.steps)).sum();
    let states = evidence.behaviour.states();
    let mut values: Vec<StateValues> = states
        .iter()
        .enumerate()
        .map(|(s, state)| {
            let mut episodes = 0usize;
            let (mut g, mut gp) = (0.0, 0.0);
            let (mut starts, mut steps) = (0u64, 0u64);
            let mut fired = vec![0u32; state.transitions.len()];
            for e in &evidence.episodes {
                for (count, f) in fired.iter_mut().zip(e.fired[s]) {
                    *count += f;
                }
                let Some(first) = e.first_visit[s] else {
                    continue;
                };
                episodes += 1;
                starts += u64::from(first == 0);
                g += e.reward;
                gp += proportional_return(e.reward, e.time_in[s], e.steps);
                steps += u64::from(e.time_in[s]);
            }
            let mean = |sum: f64| (episodes > 0).then(|| sum / episodes as f64);
            StateValues {
                state: s as u8,
                episodes,
                time_share: steps as f64 / total_steps,
                value: mean(g),
                proportional: mean(gp),
                fired,
                visits: starts,
                steps,
            }
        })
        .collect();
    // Besides the episodes that start in a state, its visits are the firings into it.
    for (u, state) in states.iter().enumerate() {
        for (t, transition) in state.transitions.iter().enumerate() {
            let n = u64::from(values[u].fired[t]);
            values[transition.destination as usize].visits += n;
        }
    }
    values
}

/// GP(s; e) = G_T · k_s / T.
pub fn proportional_return(reward: f64, time_in: u32, steps: u32) -> f64 {
    reward * f64::from(time_in) / f64::from(steps)
}
