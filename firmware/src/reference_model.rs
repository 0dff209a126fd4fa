//! The e-puck reference model 1.2 (the aggregation AutoMoDe's e-puck layer ran): what the
//! behaviours and conditions see of the raw sensors.
//!
//! Follows demiurge-epuck-dao's `ReferenceModel1Dot2.cpp` and `RabMessageBuffer.cpp`:
//! - proximity P: S = Σ value_i at angle_i, P = S scaled to length min(1, |S|);
//! - light L: unit vector along Σ value_i at angle_i if any sensor reads > 0.2, else zero
//!   (if some sensor reads > 0.2 but the sum is exactly zero, ARGoS's angle of the zero vector is 0,
//!   so L points straight ahead);
//! - ground: the last 5 readings of the 3 sensors; values < 0.03 count black, > 0.85 white;
//!   0.0 if more than 10 are black, else 1.0 if more than 10 are white, else 0.5. Before 5 readings
//!   exist the vote runs over those there are (as the C++ deque does), so the first 3 steps always
//!   see 0.5 (grey): at most 9 values cannot exceed 10;
//! - neighbours and the attraction buffer: per step one packet per sender id (packets from the
//!   robot itself are ignored; a sender's first packet of the step is skipped if its bearing is
//!   exactly 0, which the C++ treats as invalid; a later packet of the same sender replaces the
//!   kept one). n = number of senders kept. The kept packets go into the buffer in ascending id order
//!   and stay there for the step they were heard in and the next [`PACKET_LIFETIME`] steps.

use heapless::{Deque, Vec};
use pfsm_shared::robot::{GROUND_SENSORS, PROXIMITY_SENSORS};
use pfsm_shared::{Ground, Observation};

use crate::hal::{InfraredReading, Packet, MAX_PACKETS};
use crate::vector::{Plane as _, Vector2};

/// Steps a packet stays in the attraction buffer after the step it was heard in.
pub const PACKET_LIFETIME: u32 = 10;
/// Control steps of ground readings the vote runs over.
pub const GROUND_HISTORY: usize = 5;
/// A ground value below this counts as black.
pub const BLACK_THRESHOLD: f32 = 0.03;
/// A ground value above this counts as white.
pub const WHITE_THRESHOLD: f32 = 0.85;
/// A light sensor reading above this means "light seen".
pub const LIGHT_THRESHOLD: f32 = 0.2;
/// Capacity of the attraction buffer: at most [`MAX_PACKETS`] senders per step, kept
/// `PACKET_LIFETIME + 1` steps, so it never overflows.
pub const BUFFER_CAPACITY: usize = MAX_PACKETS * (PACKET_LIFETIME as usize + 1);

/// The reference model writes sensor i's angle as π / `SENSOR_ANGLE_DIVISORS[i]` (the same numbers
/// as `pfsm_shared::robot::SENSOR_ANGLES`). The unit vectors are computed from these in f64 and then
/// rounded, as ARGoS computes in double: the 90° sensor gets a tiny positive x (cos of the double
/// π/2) rather than the negative one of the f32 π/2, so an obstacle seen by it alone is "ahead" for
/// Exploration exactly as in AutoMoDe.
pub const SENSOR_ANGLE_DIVISORS: [f64; PROXIMITY_SENSORS] =
    [10.5884, 3.5999, 2.0, 1.2, 0.8571, 0.6667, 0.5806, 0.5247];

/// A packet in the attraction buffer, with its direction precomputed.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Buffered {
    heard_at: u32,
    range_cm: f32,
    /// Unit vector towards the sender.
    direction: Vector2,
}

/// How many of one ground reading's three values count black and how many white.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Votes {
    black: u32,
    white: u32,
}

impl Votes {
    fn of(reading: &[f32; GROUND_SENSORS]) -> Votes {
        let mut votes = Votes::default();
        for &v in reading {
            if v < BLACK_THRESHOLD {
                votes.black += 1;
            } else if v > WHITE_THRESHOLD {
                votes.white += 1;
            }
        }
        votes
    }
}

/// The sensor values of one step; `None` for a device that failed this step (the model then keeps
/// what it last saw from that device).
#[derive(Clone, Copy, Debug, Default)]
pub struct Readings<'a> {
    pub infrared: Option<&'a InfraredReading>,
    pub ground: Option<[f32; GROUND_SENSORS]>,
    pub packets: Option<&'a [Packet]>,
}

/// The reference model's state, updated once per control step.
#[derive(Clone, Debug)]
pub struct ReferenceModel {
    robot: u16,
    /// Unit vectors of the 8 sensor directions.
    directions: [Vector2; PROXIMITY_SENSORS],
    proximity: Vector2,
    light: Vector2,
    /// The votes of the last [`GROUND_HISTORY`] ground readings (a ring; each reading is
    /// classified once, when it arrives; slots not written yet hold no votes).
    ground_history: [Votes; GROUND_HISTORY],
    ground_next: usize,
    /// The votes summed over the ring, kept as readings come and go.
    ground_votes: Votes,
    ground: f32,
    neighbours: u8,
    /// Oldest first: packets are appended with the current time, so the expired ones are always
    /// at the front.
    buffer: Deque<Buffered, BUFFER_CAPACITY>,
    /// Steps seen so far (the buffer's clock).
    time: u32,
}

impl ReferenceModel {
    /// A model for robot `robot` (whose own packets it ignores), before any step.
    pub fn new(robot: u16) -> ReferenceModel {
        let mut directions = [Vector2::ZERO; PROXIMITY_SENSORS];
        for (d, &divisor) in directions.iter_mut().zip(SENSOR_ANGLE_DIVISORS.iter()) {
            let angle = core::f64::consts::PI / divisor;
            *d = Vector2::new(libm::cos(angle) as f32, libm::sin(angle) as f32);
        }
        ReferenceModel {
            robot,
            directions,
            proximity: Vector2::ZERO,
            light: Vector2::ZERO,
            ground_history: [Votes::default(); GROUND_HISTORY],
            ground_next: 0,
            ground_votes: Votes::default(),
            ground: 0.5,
            neighbours: 0,
            buffer: Deque::new(),
            time: 0,
        }
    }

    /// Takes in one step's readings.
    pub fn update(&mut self, readings: Readings<'_>) {
        if let Some(ir) = readings.infrared {
            self.update_infrared(ir);
        }
        if let Some(g) = readings.ground {
            self.update_ground(g);
        }
        self.update_packets(readings.packets);
        self.time = self.time.wrapping_add(1);
    }

    /// Σ_i proximity_i · d_i and Σ_i light_i · d_i over the sensor directions d_i, each summed in
    /// sensor order (the rounding of the reference model). A hand kernel on the components, both
    /// sums in one loop: nalgebra's `s += v * d` in two loops costs 17 more instructions per control
    /// step (2,223.6 instead of 2,206.2 in `examples/step_cost.rs`, callgrind).
    fn sums(&self, ir: &InfraredReading) -> (Vector2, Vector2) {
        let [mut px, mut py, mut lx, mut ly] = [0.0f32; 4];
        for ((&p, &l), d) in ir
            .proximity
            .iter()
            .zip(ir.light.iter())
            .zip(self.directions.iter())
        {
            let [dx, dy] = d.data.0[0];
            [px, py, lx, ly] = [px + p * dx, py + p * dy, lx + l * dx, ly + l * dy];
        }
        (Vector2::new(px, py), Vector2::new(lx, ly))
    }

    /// Out of line: inlined into the control step, LLVM lays the whole step out worse (2,308.6
    /// instructions per step instead of 2,206.2 in `examples/step_cost.rs`, callgrind).
    #[inline(never)]
    fn update_infrared(&mut self, ir: &InfraredReading) {
        let (proximity, light) = self.sums(ir);
        let length = proximity.norm();
        self.proximity = if length > 1.0 {
            (1.0 / length) * proximity
        } else {
            proximity
        };

        let seen = ir.light.iter().any(|&v| v > LIGHT_THRESHOLD);
        let length = light.norm();
        self.light = if !seen {
            Vector2::ZERO
        } else if length > 0.0 {
            (1.0 / length) * light
        } else {
            Vector2::FORWARD
        };
    }

    fn update_ground(&mut self, reading: [f32; GROUND_SENSORS]) {
        // The reading replaces the oldest in the ring (no votes while fewer than five came).
        let votes = Votes::of(&reading);
        let oldest = core::mem::replace(&mut self.ground_history[self.ground_next], votes);
        self.ground_next = (self.ground_next + 1) % GROUND_HISTORY;
        self.ground_votes.black = self.ground_votes.black - oldest.black + votes.black;
        self.ground_votes.white = self.ground_votes.white - oldest.white + votes.white;
        let Votes { black, white } = self.ground_votes;
        self.ground = if black > 10 {
            0.0
        } else if white > 10 {
            1.0
        } else {
            0.5
        };
    }

    fn update_packets(&mut self, packets: Option<&[Packet]>) {
        let now = self.time;
        while self
            .buffer
            .front()
            .is_some_and(|b| now.wrapping_sub(b.heard_at) > PACKET_LIFETIME)
        {
            self.buffer.pop_front();
        }
        let Some(packets) = packets else {
            return;
        };
        // One packet per sender, ascending ids (the C++ std::map).
        let mut kept: Vec<Packet, MAX_PACKETS> = Vec::new();
        for p in packets.iter().filter(|p| p.sender != self.robot) {
            match kept.iter_mut().find(|k| k.sender == p.sender) {
                Some(k) => *k = *p,
                None if p.bearing != 0.0 => {
                    // A receiver hands over at most MAX_PACKETS packets per step; senders beyond
                    // that in a longer slice are not heard.
                    let _ = kept.push(*p);
                }
                None => {}
            }
        }
        kept.sort_unstable_by_key(|p| p.sender);
        self.neighbours = kept.len() as u8;
        for p in &kept {
            let _ = self.buffer.push_back(Buffered {
                heard_at: now,
                range_cm: p.range_cm,
                direction: Vector2::from_polar(1.0, p.bearing),
            });
        }
    }

    /// The aggregated proximity vector P (length ≤ 1, towards the obstacle).
    pub fn proximity(&self) -> Vector2 {
        self.proximity
    }

    /// The light vector L (unit towards the light, or zero).
    pub fn light(&self) -> Vector2 {
        self.light
    }

    /// The ground value: 0.0 black, 0.5 grey, 1.0 white.
    pub fn ground(&self) -> f32 {
        self.ground
    }

    /// Distinct robots heard this step.
    pub fn neighbours(&self) -> u8 {
        self.neighbours
    }

    /// A = Σ over buffered packets of (α / (1 + range_cm)) towards the sender.
    pub fn attraction(&self, alpha: f32) -> Vector2 {
        let mut a = Vector2::ZERO;
        for b in &self.buffer {
            a += (alpha / (1.0 + b.range_cm)) * b.direction;
        }
        a
    }

    /// What the conditions see this step.
    pub fn observation(&self) -> Observation {
        Observation {
            ground: Ground::from_value(self.ground),
            neighbours: self.neighbours,
        }
    }
}
