//! The floor: coloured patches on a grey background, read by the ground sensors and by score rules.

use crate::geometry::{ArenaVector as _, Vec2};

/// Grey level the e-puck ground sensor reads on ARGoS' `GRAY50` (127/255).
pub const GREY: f32 = 127.0 / 255.0;
/// Grey level of black.
pub const BLACK: f32 = 0.0;
/// Grey level of white.
pub const WHITE: f32 = 1.0;

/// A region of the plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// Points at distance ≤ `radius` from `centre` (ARGoS tests `d <= radius`).
    Disc { centre: Vec2, radius: f32 },
    /// Points `p` with `p · normal ≤ offset` (e.g. the nest `y ≤ −0.6`: normal (0, 1), offset −0.6).
    HalfPlane { normal: Vec2, offset: f32 },
}

impl Shape {
    pub fn contains(&self, p: Vec2) -> bool {
        match *self {
            Shape::Disc { centre, radius } => (p - centre).norm_squared() <= radius * radius,
            Shape::HalfPlane { normal, offset } => p.dot(&normal) <= offset,
        }
    }

    /// Signed distance from `p` to the boundary (negative inside).
    fn signed_distance(&self, p: Vec2) -> f32 {
        match *self {
            Shape::Disc { centre, radius } => (p - centre).norm() - radius,
            Shape::HalfPlane { normal, offset } => (p.dot(&normal) - offset) / normal.norm(),
        }
    }

    pub(crate) fn is_valid(&self) -> bool {
        match *self {
            Shape::Disc { centre, radius } => {
                centre.is_finite() && radius.is_finite() && radius > 0.0
            }
            Shape::HalfPlane { normal, offset } => {
                normal.is_finite() && offset.is_finite() && normal.norm_squared() > 0.0
            }
        }
    }
}

/// A patch of one grey level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Patch {
    pub shape: Shape,
    pub grey: f32,
}

/// Patches in priority order (the first that contains a point colours it) over a background.
#[derive(Clone, Debug, PartialEq)]
pub struct Floor {
    pub background: f32,
    pub patches: Vec<Patch>,
}

impl Floor {
    /// The grey level of every point within `reach` of `p`, if they all have the same (known
    /// without testing them one by one: each patch is wholly inside or outside that disc).
    pub fn uniform_around(&self, p: Vec2, reach: f32) -> Option<f32> {
        // Far above the rounding of the distances, so a point the disc test calls uniform is.
        const SLACK: f32 = 1e-4;
        for patch in &self.patches {
            let d = patch.shape.signed_distance(p);
            if d < -(reach + SLACK) {
                return Some(patch.grey);
            }
            if d <= reach + SLACK {
                return None;
            }
        }
        Some(self.background)
    }

    /// Grey level in [0, 1] at `p`.
    pub fn grey_at(&self, p: Vec2) -> f32 {
        self.patches
            .iter()
            .find(|patch| patch.shape.contains(p))
            .map_or(self.background, |patch| patch.grey)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_uniform_disc_has_one_colour_throughout() {
        let floor = crate::Mission::foraging().floor;
        let (mut uniform, mut mixed) = (0, 0);
        for i in 0..200 {
            for j in 0..200 {
                let p = Vec2::new(i as f32 * 0.0125 - 1.25, j as f32 * 0.0125 - 1.25);
                let reach = 0.03;
                let seen: Vec<f32> = (0..64)
                    .flat_map(|k| {
                        let dir = Vec2::from_angle(k as f32 * core::f32::consts::TAU / 64.0);
                        [0.0, 0.5, 1.0].map(|f| floor.grey_at(p + dir * (reach * f)))
                    })
                    .collect();
                match floor.uniform_around(p, reach) {
                    Some(grey) => {
                        uniform += 1;
                        assert!(seen.iter().all(|&g| g == grey), "{p:?}");
                    }
                    None => mixed += 1,
                }
            }
        }
        assert!(
            uniform > 30_000 && mixed > 1_000,
            "{uniform} uniform, {mixed} mixed"
        );
    }
}
