//! The six Chocolate behaviours: what a state does with the wheels at each step.
//!
//! Exactly AutoMoDe's modules (automode-pfsm.md §4), on the reference model's vectors. Gains and
//! the turn limit are used truncated, as AutoMoDe stores them in integers.

use pfsm_shared::robot::MAX_WHEEL_SPEED_CM_S;
use pfsm_shared::Behaviour;

use crate::random::RobotRng;
use crate::reference_model::ReferenceModel;
use crate::vector::{Plane as _, Vector2};

/// Below this length a behaviour's vector is replaced by straight ahead.
pub const MIN_VECTOR_LENGTH: f32 = 0.1;
/// Exploration reacts to an aggregated proximity of at least this value.
pub const OBSTACLE_THRESHOLD: f32 = 0.1;

/// Wheel speeds in cm/s.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelSpeeds {
    pub left: f32,
    pub right: f32,
}

impl WheelSpeeds {
    pub const STOP: WheelSpeeds = WheelSpeeds {
        left: 0.0,
        right: 0.0,
    };
}

/// AutoMoDe's vector-to-wheels rule: a vector on the left (0 < θ < π) gives (cos θ, 1), any other
/// gives (1, cos θ), both scaled so the faster wheel runs at vmax; the zero vector stops.
///
/// 0 < θ < π is tested as y > 0 and cos θ computed as x / |v|, which is what the angle test and
/// the cosine give without the rounding of an atan2/cos round trip.
pub fn wheels_from_vector(v: Vector2) -> WheelSpeeds {
    let length = v.norm();
    if length == 0.0 {
        return WheelSpeeds::STOP;
    }
    let cos = v.x / length;
    let (left, right) = if v.y > 0.0 { (cos, 1.0) } else { (1.0, cos) };
    let scale = MAX_WHEEL_SPEED_CM_S / left.abs().max(right.abs());
    WheelSpeeds {
        left: scale * left,
        right: scale * right,
    }
}

/// `v`, or straight ahead if `v` is shorter than [`MIN_VECTOR_LENGTH`].
fn or_forward(v: Vector2) -> Vector2 {
    if v.norm() < MIN_VECTOR_LENGTH {
        Vector2::FORWARD
    } else {
        v
    }
}

/// Which way Exploration turns away from an obstacle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Turn {
    Left,
    Right,
}

/// Exploration's two modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Exploration {
    RandomWalk,
    /// Turning on the spot for `steps` more steps.
    Avoid {
        steps: i32,
        turn: Turn,
    },
}

/// A behaviour with its running state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActiveBehaviour {
    behaviour: Behaviour,
    exploration: Exploration,
}

impl ActiveBehaviour {
    /// `behaviour`, freshly reset.
    pub fn new(behaviour: Behaviour) -> ActiveBehaviour {
        ActiveBehaviour {
            behaviour,
            exploration: Exploration::RandomWalk,
        }
    }

    /// Which behaviour this is.
    pub fn behaviour(&self) -> Behaviour {
        self.behaviour
    }

    /// Exploration's mode (always `RandomWalk` for other behaviours).
    pub fn exploration(&self) -> Exploration {
        self.exploration
    }

    /// Puts the behaviour back in its initial condition (done on entering its state).
    pub fn reset(&mut self) {
        self.exploration = Exploration::RandomWalk;
    }

    /// One step: the wheel speeds for what the reference model sees.
    pub fn run(&mut self, model: &ReferenceModel, rng: &mut RobotRng) -> WheelSpeeds {
        let vmax = MAX_WHEEL_SPEED_CM_S;
        let p = model.proximity();
        match self.behaviour {
            Behaviour::Exploration { rwm } => match self.exploration {
                Exploration::RandomWalk => {
                    // Obstacle ahead: |P| ≥ 0.1 and ∠P in [−π/2, π/2], i.e. x ≥ 0.
                    if p.norm() >= OBSTACLE_THRESHOLD && p.x >= 0.0 {
                        let limit = Behaviour::effective_rwm(rwm);
                        let steps = rng.below(limit) as i32;
                        let turn = if p.y < 0.0 { Turn::Left } else { Turn::Right };
                        self.exploration = Exploration::Avoid { steps, turn };
                    }
                    WheelSpeeds {
                        left: vmax,
                        right: vmax,
                    }
                }
                Exploration::Avoid { steps, turn } => {
                    let steps = steps - 1;
                    self.exploration = if steps <= 0 {
                        Exploration::RandomWalk
                    } else {
                        Exploration::Avoid { steps, turn }
                    };
                    match turn {
                        Turn::Left => WheelSpeeds {
                            left: -vmax,
                            right: vmax,
                        },
                        Turn::Right => WheelSpeeds {
                            left: vmax,
                            right: -vmax,
                        },
                    }
                }
            },
            Behaviour::Stop => WheelSpeeds::STOP,
            Behaviour::Phototaxis => wheels_from_vector(or_forward(model.light() - 5.0 * p)),
            Behaviour::AntiPhototaxis => wheels_from_vector(or_forward(-model.light() - 5.0 * p)),
            Behaviour::Attraction { att } => {
                let alpha = Behaviour::effective_gain(att);
                wheels_from_vector(or_forward(model.attraction(alpha) - 6.0 * p))
            }
            Behaviour::Repulsion { rep } => {
                let alpha = Behaviour::effective_gain(rep);
                // α scales A, which already carries α: AutoMoDe applies it twice.
                wheels_from_vector(or_forward(-alpha * model.attraction(alpha) - 5.0 * p))
            }
        }
    }
}
