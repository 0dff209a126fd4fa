//! Kinematic differential drive with contact resolution.
//!
//! ARGoS moves e-pucks with a 2-D rigid-body engine whose wheel constraint has a bounded force; a
//! robot driving into a still one barely pushes it. Here each robot follows its noisy wheel speeds
//! along an exact arc, then overlaps are relaxed: a robot–robot overlap is undone by the robots
//! that moved into it (in proportion to how far each moved towards the other; half each if
//! neither did), a robot–wall overlap by the robot alone. A robot still overlapping after the
//! relaxation passes goes back to its previous pose, which was overlap-free.

use crate::geometry::{normalize_angle, sin_cos, ArenaVector as _, Plane as _, Vec2};
use crate::world::{clear_of_walls, World};
use pfsm_shared::robot::{BODY_RADIUS, CONTROL_PERIOD_MS, INTER_WHEEL_DISTANCE};

/// Largest displacement per sub-step: far below a body diameter, so nothing tunnels.
const MAX_SUBSTEP_DISPLACEMENT: f32 = 0.02;
/// Relaxation passes per sub-step.
const RELAXATION_PASSES: usize = 8;
/// Overlap below this is treated as contact (metres).
pub(crate) const CONTACT_TOLERANCE: f32 = 1e-6;
/// Contacts farther than this before relaxation cannot become overlaps during it.
const CONTACT_MARGIN: f32 = 0.02;

/// Pose change of a differential-drive robot facing `facing` (cos, sin of `heading`) moving for
/// `dt` seconds with wheel speeds in m/s: new position, heading and facing, along the exact arc.
pub fn drive(
    position: Vec2,
    heading: f32,
    facing: Vec2,
    left: f32,
    right: f32,
    dt: f32,
) -> (Vec2, f32, Vec2) {
    let v = 0.5 * (left + right);
    let omega = (right - left) / INTER_WHEEL_DISTANCE;
    let turn = omega * dt;
    if turn == 0.0 {
        return (position + facing * (v * dt), heading, facing);
    }
    let (s, c) = sin_cos(turn);
    let new_facing = facing.rotate(c, s);
    let delta = if turn.abs() < 1e-4 {
        // Chord of a nearly straight arc: direction at mid-turn, length v·dt.
        facing.rotate(1.0, 0.5 * turn) * (v * dt)
    } else {
        let k = v / omega;
        Vec2::new(k * (new_facing.y - facing.y), k * (facing.x - new_facing.x))
    };
    (
        position + delta,
        normalize_angle(heading + turn),
        new_facing,
    )
}

impl World {
    /// Moves every robot through one control period.
    pub(crate) fn advance(&mut self) {
        let dt = CONTROL_PERIOD_MS as f32 / 1000.0;
        let sigma = self.mission.noise.wheel_std;
        // Noisy wheel speeds in m/s, drawn in robot order, left then right.
        let s = &mut self.scratch;
        s.moved.clear();
        let mut fastest = 0.0f32;
        for &(l, r) in &self.wheels {
            let (mut l, mut r) = (l * 0.01, r * 0.01);
            if sigma > 0.0 {
                l += l * sigma * self.streams.wheels.normal();
                r += r * sigma * self.streams.wheels.normal();
            }
            fastest = fastest.max(l.abs()).max(r.abs());
            s.moved.push(Vec2::new(l, r)); // wheel speeds until the sub-steps use them
        }
        let substeps = ((fastest * dt / MAX_SUBSTEP_DISPLACEMENT).ceil() as usize).max(1);
        let h = dt / substeps as f32;
        let mut speeds = core::mem::take(&mut self.scratch.moved);
        for _ in 0..substeps {
            self.scratch.prev_pos.clear();
            self.scratch.prev_pos.extend_from_slice(&self.pos);
            self.scratch.prev_heading.clear();
            self.scratch.prev_heading.extend_from_slice(&self.heading);
            for (i, w) in speeds.iter().enumerate() {
                let (p, th, f) = drive(self.pos[i], self.heading[i], self.facing[i], w.x, w.y, h);
                self.pos[i] = p;
                self.heading[i] = th;
                self.facing[i] = f;
            }
            self.resolve_contacts();
        }
        speeds.clear();
        self.scratch.moved = speeds;
    }

    /// Removes the overlaps the last motion created.
    fn resolve_contacts(&mut self) {
        let n = self.pos.len();
        let s = &mut self.scratch;
        s.moved.clear();
        s.moved
            .extend(self.pos.iter().zip(&s.prev_pos).map(|(a, b)| *a - *b));
        // Candidate contacts, found once; relaxation moves robots by less than the margin.
        s.near_walls.clear();
        let reach = 2.0 * BODY_RADIUS + CONTACT_MARGIN;
        s.pairs.clear();
        if !self.near.close_pairs_since(&self.pos, reach, &mut s.pairs) {
            let found = self.fine.close_pairs(&self.pos, reach);
            s.pairs.extend(found.iter().map(|p| (p.i, p.j)));
        }
        for i in 0..n {
            let p = self.pos[i];
            if clear_of_walls(self.inner_min, p, BODY_RADIUS + CONTACT_MARGIN) {
                continue;
            }
            for (k, w) in self.walls.iter().enumerate() {
                if w.plane_distance(p) < BODY_RADIUS + CONTACT_MARGIN {
                    s.near_walls.push((i as u32, k as u32));
                }
            }
        }
        let min = 2.0 * BODY_RADIUS;
        for _ in 0..RELAXATION_PASSES {
            let mut worst = 0.0f32;
            for &(i, j) in &s.pairs {
                let (i, j) = (i as usize, j as usize);
                let d = self.pos[j] - self.pos[i];
                let dist = d.norm();
                let overlap = min - dist;
                if overlap <= CONTACT_TOLERANCE {
                    continue;
                }
                worst = worst.max(overlap);
                let normal = if dist > 0.0 {
                    d * (1.0 / dist)
                } else {
                    Vec2::new(1.0, 0.0)
                };
                let wi = s.moved[i].dot(&normal).max(0.0);
                let wj = (-s.moved[j].dot(&normal)).max(0.0);
                let share_i = if wi + wj > 0.0 { wi / (wi + wj) } else { 0.5 };
                self.pos[i] -= normal * (overlap * share_i);
                self.pos[j] += normal * (overlap * (1.0 - share_i));
            }
            for &(i, k) in &s.near_walls {
                let (i, k) = (i as usize, k as usize);
                let rect = &self.walls[k].rect;
                let p = self.pos[i];
                let q = rect.closest_point(p);
                let d = p - q;
                let dist = d.norm();
                let overlap = BODY_RADIUS - dist;
                if overlap <= CONTACT_TOLERANCE {
                    continue;
                }
                worst = worst.max(overlap);
                let out = if dist > 0.0 {
                    d * (1.0 / dist)
                } else {
                    -rect.normal
                };
                self.pos[i] = p + out * overlap;
            }
            if worst <= CONTACT_TOLERANCE {
                return;
            }
        }
        self.revert_overlapping();
    }

    /// Sends robots that still overlap back to their previous poses until none does.
    fn revert_overlapping(&mut self) {
        let min = 2.0 * BODY_RADIUS - CONTACT_TOLERANCE;
        loop {
            self.fine.rebuild(&self.pos);
            let mut reverted = false;
            for i in 0..self.pos.len() {
                let p = self.pos[i];
                let mut blocked = self
                    .walls
                    .iter()
                    .any(|w| w.rect.distance(p) < BODY_RADIUS - CONTACT_TOLERANCE);
                self.fine
                    .for_each_near(p, 2.0 * BODY_RADIUS + CONTACT_MARGIN, |j| {
                        blocked |= j != i && (self.pos[j] - p).norm_squared() < min * min;
                    });
                if blocked && self.pos[i] != self.scratch.prev_pos[i] {
                    self.pos[i] = self.scratch.prev_pos[i];
                    self.heading[i] = self.scratch.prev_heading[i];
                    self.facing[i] = Vec2::from_angle(self.heading[i]);
                    reverted = true;
                }
            }
            if !reverted {
                return;
            }
        }
    }
}
