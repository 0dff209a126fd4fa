//! The ARGoS e-puck sensor models evaluated on the current poses.

use crate::geometry::{bearing, bearings, segment_enters_disc, Plane as _, Vec2};
use crate::model::{BODY_HEIGHT, PROXIMITY_RANGE, PROXIMITY_RING_RADIUS};
use crate::neighbourhood::NEAR_BODIES;
use crate::sensors::{
    light_angle_factor, light_response, proximity_response, Packet, SensorReadings,
};
use crate::world::{clear_of_walls, World};
use pfsm_shared::robot::{BODY_RADIUS, GROUND_SENSOR_OFFSETS, PROXIMITY_SENSORS};

/// Centre-to-centre distance within which another robot can meet a proximity ray.
const RAY_REACH: f32 = PROXIMITY_RING_RADIUS + PROXIMITY_RANGE + BODY_RADIUS;
/// Distance beyond rounding (metres) by which both ends of a ray must clear a wall's inner face for
/// the ray to be known to miss the wall.
const FACE_MARGIN: f32 = 1e-6;

/// The bit set of walls `0..count` (at most [`crate::mission::MAX_WALLS`]).
fn every_wall(count: usize) -> u64 {
    u64::MAX.checked_shr(64 - count as u32).unwrap_or(0)
}

impl World {
    pub(crate) fn sense_robot(&mut self, robot: usize, out: &mut SensorReadings) {
        self.sense_proximity(robot, &mut out.proximity);
        if self.senses.light {
            self.sense_light(robot, &mut out.light);
        } else {
            out.light = [0.0; PROXIMITY_SENSORS];
        }
        if self.senses.ground {
            self.sense_ground(robot, &mut out.ground);
        } else {
            out.ground = [0.0; 3];
        }
        if self.senses.packets {
            self.sense_packets(robot, &mut out.packets);
        } else {
            out.packets.clear();
        }
    }

    /// [`World::sense_robot`] for every robot. Each sensor draws its noise from its own stream in
    /// robot order, so sensing sensor by sensor over the swarm gives the same numbers as robot by
    /// robot, and lets the bearings be computed in batches.
    pub(crate) fn sense_swarm(&mut self, out: &mut [SensorReadings]) {
        for (robot, readings) in out.iter_mut().enumerate() {
            self.sense_proximity(robot, &mut readings.proximity);
        }
        if self.senses.light {
            self.sense_light_all(out);
        } else {
            out.iter_mut()
                .for_each(|r| r.light = [0.0; PROXIMITY_SENSORS]);
        }
        // Each sensor is asked once per step whether it is simulated, not once per robot.
        if self.senses.ground {
            for (robot, readings) in out.iter_mut().enumerate() {
                self.sense_ground(robot, &mut readings.ground);
            }
        } else {
            out.iter_mut().for_each(|r| r.ground = [0.0; 3]);
        }
        if self.senses.packets {
            for (robot, readings) in out.iter_mut().enumerate() {
                self.sense_packets(robot, &mut readings.packets);
            }
        } else {
            out.iter_mut().for_each(|r| r.packets.clear());
        }
    }

    fn sense_proximity(&mut self, robot: usize, out: &mut [f32; PROXIMITY_SENSORS]) {
        let p = self.pos[robot];
        let f = self.facing[robot];
        // Computed in a local array and stored once: a vector load of readings just stored one
        // by one would wait for the stores.
        let mut readings = [0.0; PROXIMITY_SENSORS];
        let reach = PROXIMITY_RING_RADIUS + PROXIMITY_RANGE;
        // Walls a ray can reach, as a bit set (missions have at most 64 walls).
        let mut walls = 0u64;
        if !self.clear_of_walls(p, reach) {
            for (k, w) in self.walls.iter().enumerate() {
                if w.plane_distance(p) < reach {
                    walls |= 1 << k;
                }
            }
        }
        // Robots a ray can reach, relative to this one (at most all neighbours; found once, not
        // per ray).
        let mut buffer = [Vec2::default(); NEAR_BODIES + 1];
        let bodies = self.near.within(robot, RAY_REACH, &mut buffer);
        if walls != 0 || !bodies.is_empty() {
            for (k, reading) in readings.iter_mut().enumerate() {
                let dir = self.ray_dirs[k].rotate(f.x, f.y);
                let start = p + dir * PROXIMITY_RING_RADIUS;
                let delta = dir * PROXIMITY_RANGE;
                let mut nearest = f32::INFINITY;
                let mut rest = walls;
                while rest != 0 {
                    let k = rest.trailing_zeros() as usize;
                    rest &= rest - 1;
                    let wall = &self.walls[k];
                    // A ray that starts and ends on the inner side of the wall's face misses it.
                    if wall.plane_distance(start) > FACE_MARGIN
                        && wall.plane_distance(start + delta) > FACE_MARGIN
                    {
                        continue;
                    }
                    if let Some(t) = wall.rect.segment_enters(start, delta) {
                        nearest = nearest.min(t);
                    }
                }
                let from = start - p;
                bodies.for_each(|rel| {
                    if let Some(t) = segment_enters_disc(from, delta, rel, BODY_RADIUS) {
                        nearest = nearest.min(t);
                    }
                });
                if nearest.is_finite() {
                    *reading = proximity_response(nearest * PROXIMITY_RANGE);
                }
            }
        }
        let noise = self.mission.noise.proximity;
        if noise > 0.0 {
            let noise = self
                .streams
                .proximity
                .symmetric_array::<PROXIMITY_SENSORS>(noise);
            for (reading, noise) in readings.iter_mut().zip(noise) {
                *reading = (*reading + noise).clamp(0.0, 1.0);
            }
        }
        *out = readings;
    }

    /// Whether a body or a wall is between the robot's base and the light (ARGoS' occlusion ray
    /// from the robot origin, at floor level, to the light).
    fn light_occluded(&self, robot: usize, p: Vec2, to_light: Vec2, height: f32) -> bool {
        let horizontal = to_light.norm();
        // The ray climbs past a body of height h after h/height of the way.
        let body_reach = if height > BODY_HEIGHT {
            horizontal * BODY_HEIGHT / height
        } else {
            horizontal
        };
        let reach = body_reach + BODY_RADIUS;
        let hides = |rel: Vec2| {
            segment_enters_disc(Vec2::default(), to_light, rel, BODY_RADIUS)
                .is_some_and(|t| t * height <= BODY_HEIGHT)
        };
        let mut buffer = [Vec2::default(); NEAR_BODIES + 1];
        let occluded = self.near.within(robot, reach, &mut buffer).any(hides);
        if occluded {
            return true;
        }
        let mut candidates = self.light_walls;
        if !clear_of_walls(self.light_inner_min, p, 0.0) {
            candidates = every_wall(self.walls.len());
        }
        while candidates != 0 {
            let w = &self.walls[candidates.trailing_zeros() as usize];
            candidates &= candidates - 1;
            let wall_reach = if height > w.height {
                horizontal * w.height / height
            } else {
                horizontal
            };
            if w.plane_distance(p) <= wall_reach
                && w.rect
                    .segment_enters(p, to_light)
                    .is_some_and(|t| t * height <= w.height)
            {
                return true;
            }
        }
        false
    }

    /// The direction to the light and the intensity it brings before the per-sensor angle factor
    /// (0 when there is no light, or it is hidden or too far).
    fn light_view(&self, robot: usize) -> (Vec2, f32) {
        let Some(light) = self.mission.light else {
            return (Vec2::default(), 0.0);
        };
        let p = self.pos[robot];
        let to_light = light.position - p;
        if self.light_occluded(robot, p, to_light, light.height) {
            return (to_light, 0.0);
        }
        let distance = (to_light.norm_squared() + light.height * light.height).sqrt();
        (to_light, light_response(distance / light.intensity))
    }

    /// The eight light readings for a light of intensity `base` at `bearing` in the robot's
    /// frame, with this robot's draw of sensor noise.
    #[inline]
    fn light_readings(&mut self, base: f32, bearing: f32) -> [f32; PROXIMITY_SENSORS] {
        let mut readings = [0.0; PROXIMITY_SENSORS];
        if base > 0.0 {
            for (reading, sensor) in readings.iter_mut().zip(self.light_angles) {
                // Both in (−π, π]: the angular distance without wrapping loops.
                let apart = (bearing - sensor).abs();
                let angular_distance = apart.min(core::f32::consts::TAU - apart);
                *reading += base * light_angle_factor(angular_distance);
            }
        }
        let noise = self.mission.noise.light;
        let noise = if noise > 0.0 {
            self.streams
                .light
                .symmetric_array::<PROXIMITY_SENSORS>(noise)
        } else {
            [0.0; PROXIMITY_SENSORS]
        };
        for (reading, noise) in readings.iter_mut().zip(noise) {
            *reading = (*reading + noise).clamp(0.0, 1.0);
        }
        readings
    }

    fn sense_light(&mut self, robot: usize, out: &mut [f32; PROXIMITY_SENSORS]) {
        let (to_light, base) = self.light_view(robot);
        let bearing = bearing(to_light.y, to_light.x, self.heading[robot]);
        *out = self.light_readings(base, bearing);
    }

    /// [`World::sense_light`] for every robot, in passes: the bearings of all robots are computed
    /// together in one loop that vectorises (the same numbers, robot by robot).
    fn sense_light_all(&mut self, out: &mut [SensorReadings]) {
        let mut pass = core::mem::take(&mut self.scratch.light);
        pass.resize(out.len());
        for robot in 0..out.len() {
            let (to_light, base) = self.light_view(robot);
            (pass.y[robot], pass.x[robot], pass.base[robot]) = (to_light.y, to_light.x, base);
        }
        bearings(&pass.y, &pass.x, &self.heading, &mut pass.bearing);
        for (robot, readings) in out.iter_mut().enumerate() {
            readings.light = self.light_readings(pass.base[robot], pass.bearing[robot]);
        }
        self.scratch.light = pass;
    }

    fn sense_ground(&mut self, robot: usize, out: &mut [f32; 3]) {
        let p = self.pos[robot];
        let f = self.facing[robot];
        let noise = self.mission.noise.ground;
        // Most of the time the whole underside is one colour: one look at the floor for all three.
        let uniform = self
            .mission
            .floor
            .uniform_around(p, self.ground_sensor_reach);
        for (k, &(dx, dy)) in GROUND_SENSOR_OFFSETS.iter().enumerate() {
            let mut reading = uniform.unwrap_or_else(|| {
                let at = p + Vec2::new(dx, dy).rotate(f.x, f.y);
                self.mission.floor.grey_at(at)
            });
            if noise > 0.0 {
                reading += self.streams.ground.symmetric(noise);
            }
            out[2 - k] = reading.clamp(0.0, 1.0);
        }
    }

    fn sense_packets(&mut self, robot: usize, out: &mut Vec<Packet>) {
        out.clear();
        // Loss is drawn for every sender in range, in id order, before line of sight is decided:
        // most messages are lost, and those need no sight test.
        let range = self.mission.rab_range;
        for sender in self.near.of(robot) {
            if sender.distance >= range {
                continue;
            }
            if self.streams.rab.lost() {
                continue;
            }
            if !self.near.in_sight(robot, sender) {
                continue;
            }
            out.push(Packet {
                sender: sender.other as u16,
                range_cm: sender.distance * 100.0 - 7.0,
                bearing: bearing(sender.rel.y, sender.rel.x, self.heading[robot]),
            });
        }
        // Nearest first (ties by id), whatever order the neighbourhood lists them in.
        if out.len() > 1 {
            out.sort_unstable_by(|a, b| {
                a.range_cm
                    .total_cmp(&b.range_cm)
                    .then(a.sender.cmp(&b.sender))
            });
        }
    }
}
