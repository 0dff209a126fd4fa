//! The walled arena: a list of box walls, as ARGoS scenarios declare them.

use crate::geometry::{ArenaVector as _, Rect, Vec2};

/// A wall: a box standing on the floor, seen from above.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wall {
    pub rect: Rect,
    /// Height in metres (the light and the sensors decide by it whether the wall is in their way).
    pub height: f32,
}

/// The walls that keep the robots in.
///
/// Walls whose `rect.normal` points away from the origin are "outward" walls of a convex arena;
/// the simulator only uses the box geometry, so any layout works.
#[derive(Clone, Debug, PartialEq)]
pub struct Arena {
    pub walls: Vec<Wall>,
}

impl Arena {
    /// Regular polygon of `sides` walls whose centres lie at `apothem` from the origin, the first at
    /// angle 0 and the others every 2π/`sides` counter-clockwise (the layout of the AutoMoDe
    /// dodecagon: walls centred at 0°, 30°, …).
    pub fn regular_polygon(
        sides: usize,
        side: f32,
        apothem: f32,
        thickness: f32,
        height: f32,
    ) -> Self {
        let walls = (0..sides)
            .map(|i| {
                let angle = i as f32 * core::f32::consts::TAU / sides as f32;
                let normal = Vec2::from_angle(angle);
                Wall {
                    rect: Rect {
                        centre: normal * apothem,
                        normal,
                        half_thickness: thickness * 0.5,
                        half_length: side * 0.5,
                    },
                    height,
                }
            })
            .collect();
        Self { walls }
    }

    /// The AutoMoDe dodecagon: 12 walls 0.66 m long, centres at 1.231 m, 0.01 m thick, 0.08 m high.
    pub fn dodecagon() -> Self {
        Self::regular_polygon(12, 0.66, 1.231, 0.01, 0.08)
    }

    /// Distance from `p` to the nearest wall (0 inside a wall).
    pub fn wall_distance(&self, p: Vec2) -> f32 {
        self.walls
            .iter()
            .map(|w| w.rect.distance(p))
            .fold(f32::INFINITY, f32::min)
    }

    /// Whether `p` lies on the origin's side of every wall's inner face (inside a convex arena).
    pub fn contains(&self, p: Vec2) -> bool {
        self.walls.iter().all(|w| {
            let r = &w.rect;
            p.dot(&r.normal) < r.centre.dot(&r.normal) - r.half_thickness
        })
    }

    /// Half the side of a square around the origin that holds every wall.
    pub fn extent(&self) -> f32 {
        self.walls
            .iter()
            .map(|w| {
                let r = &w.rect;
                r.centre.x.abs().max(r.centre.y.abs()) + r.half_length + r.half_thickness
            })
            .fold(0.0, f32::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dodecagon_matches_the_argos_scenario() {
        let a = Arena::dodecagon();
        assert_eq!(a.walls.len(), 12);
        // ARGoS scenario: wall_5 at (-0.615, -1.066), wall_12 at (1.066, -0.615).
        let near = |x: f32, y: f32| {
            a.walls
                .iter()
                .any(|w| (w.rect.centre - Vec2::new(x, y)).norm() < 1e-3)
        };
        assert!(near(-0.615, -1.066) && near(1.066, -0.615) && near(0.0, -1.231));
        assert!(a.contains(Vec2::new(0.0, 0.0)));
        assert!(a.contains(Vec2::new(0.0, -1.2)));
        assert!(!a.contains(Vec2::new(0.0, -1.25)));
        assert!((a.wall_distance(Vec2::new(0.0, 0.0)) - 1.226).abs() < 1e-5);
        assert!((a.wall_distance(Vec2::new(0.5, 0.0)) - 0.726).abs() < 1e-5);
    }

    #[test]
    fn corners_are_closed() {
        // Side 0.66 is a little longer than 2·apothem·tan 15° (0.6597): neighbouring walls overlap.
        let a = Arena::dodecagon();
        let corner = Vec2::from_angle(15f32.to_radians()) * (1.231 / 15f32.to_radians().cos());
        assert!(a.wall_distance(corner) == 0.0);
    }
}
