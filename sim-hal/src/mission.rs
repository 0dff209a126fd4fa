//! A mission as data: arena, floor, light, swarm, placement, run length, score rule and noise.
//!
//! Physics and sensors read only this description, so a mission (foraging, aggregation, grid
//! exploration) is a constructor and, if its objective is new, a [`ScoreRule`] variant; how to add
//! one is in `docs/missions.md`.

use crate::arena::Arena;
use crate::floor::{Floor, Patch, Shape, BLACK, GREY, WHITE};
use crate::geometry::{ArenaVector as _, Vec2};
use crate::model::ProximityRays;
use core::fmt;
use pfsm_shared::robot::{BODY_RADIUS, RAB_RANGE};
use pfsm_shared::trace::{MissionKind, MissionRecord};

/// A point light source.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    pub position: Vec2,
    /// Height above the floor, metres.
    pub height: f32,
    /// ARGoS intensity: distances are divided by it before the sensor's response curve.
    pub intensity: f32,
}

/// How the robots are placed before the first step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Placement {
    /// The AutoMoDe loop functions' draw: a, b ~ U(0, 1), swapped so a ≤ b, position
    /// b·R·(cos 2πa/b, sin 2πa/b) around `centre`, heading ~ U(0, 2π); re-drawn while the robot would
    /// touch a wall or an already placed robot, at most `max_trials` times per robot.
    UniformDisc {
        centre: Vec2,
        radius: f32,
        max_trials: u32,
    },
}

/// What the score counts.
#[derive(Clone, Debug, PartialEq)]
pub enum ScoreRule {
    /// After every step, robots in id order: inside a source → carrying; else inside the nest while
    /// carrying → score + 1, no longer carrying.
    Foraging { sources: Vec<Shape>, nest: Shape },
    /// After every step, one point per robot whose centre is inside `target` (its edge included).
    Aggregation { target: Shape },
    /// A square of `cells` × `cells` cells centred on the origin, cell index
    /// ⌊cells · (x / `extent` + ½)⌋ per axis, each with an age. After every step: the cells holding
    /// a robot centre are reset to 0, the sum of all ages is added to an objective, every age
    /// grows by 1. Score = −objective / 100.
    GridExploration { cells: u8, extent: f32 },
}

impl ScoreRule {
    /// The smallest difference two scores can have: one object, one robot-step, or the grid's
    /// 1/100 of an age (accuracy measures divide by |score| floored at it).
    pub fn resolution(&self) -> f64 {
        match self {
            ScoreRule::Foraging { .. } | ScoreRule::Aggregation { .. } => 1.0,
            ScoreRule::GridExploration { .. } => 0.01,
        }
    }

    /// The range a swarm's score can take: objects and robot-steps are counts, the grid's score
    /// is minus an age.
    pub fn range(&self) -> (f64, f64) {
        match self {
            ScoreRule::Foraging { .. } | ScoreRule::Aggregation { .. } => (0.0, f64::INFINITY),
            ScoreRule::GridExploration { .. } => (f64::NEG_INFINITY, 0.0),
        }
    }

    /// The grid cell (column, row) of a point, or `None` outside the grid (grid exploration only).
    #[inline]
    pub fn cell_of(&self, p: Vec2) -> Option<(u8, u8)> {
        let ScoreRule::GridExploration { cells, extent } = *self else {
            return None;
        };
        let index = |v: f32| {
            let i = (cells as f32 * (v / extent + 0.5)).floor();
            (0.0..cells as f32).contains(&i).then_some(i as u8)
        };
        Some((index(p.x)?, index(p.y)?))
    }
}

/// Noise levels of the ARGoS e-puck model, as the AutoMoDe scenarios set them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Noise {
    /// Relative wheel-speed noise: v ← v + v·N(0, σ), per wheel per step.
    pub wheel_std: f32,
    /// Half-width of the uniform noise added to each proximity reading.
    pub proximity: f32,
    /// Half-width of the uniform noise added to each light reading.
    pub light: f32,
    /// Half-width of the uniform noise added to each ground reading.
    pub ground: f32,
    /// Probability that a range-and-bearing packet is lost.
    pub rab_loss: f32,
}

impl Noise {
    /// `foraging.argos`: wheels 0.05, proximity/light/ground 0.05, packet loss 0.85.
    pub const ARGOS: Noise = Noise {
        wheel_std: 0.05,
        proximity: 0.05,
        light: 0.05,
        ground: 0.05,
        rab_loss: 0.85,
    };
    /// Exact readings and motion, every packet delivered: for checking geometry.
    pub const NONE: Noise = Noise {
        wheel_std: 0.0,
        proximity: 0.0,
        light: 0.0,
        ground: 0.0,
        rab_loss: 0.0,
    };
}

/// A complete mission description.
#[derive(Clone, Debug, PartialEq)]
pub struct Mission {
    pub arena: Arena,
    pub floor: Floor,
    pub light: Option<Light>,
    pub robots: usize,
    pub placement: Placement,
    /// Run length in control steps (10 per second).
    pub steps: u32,
    pub score: ScoreRule,
    pub noise: Noise,
    /// Where the proximity rays are cast (see [`ProximityRays`]).
    pub proximity_rays: ProximityRays,
    /// Which mission this is, for the dumps' mission records.
    pub kind: MissionKind,
    /// Range-and-bearing range between robot centres, metres (at most [`RAB_RANGE`]).
    pub rab_range: f32,
}

/// The part of a convex polygon where `normal · p ≤ limit` (Sutherland–Hodgman, one edge).
fn clip(polygon: &[Vec2], normal: Vec2, limit: f32) -> Vec<Vec2> {
    let mut out = Vec::with_capacity(polygon.len() + 1);
    for (i, &a) in polygon.iter().enumerate() {
        let b = polygon[(i + 1) % polygon.len()];
        let (da, db) = (a.dot(&normal) - limit, b.dot(&normal) - limit);
        if da <= 0.0 {
            out.push(a);
        }
        if (da < 0.0) != (db < 0.0) && da != db {
            out.push(a + (b - a) * (da / (da - db)));
        }
    }
    out
}

/// Area of a simple polygon (shoelace; positive counter-clockwise).
fn area(polygon: &[Vec2]) -> f32 {
    let n = polygon.len();
    (0..n)
        .map(|i| {
            let (a, b) = (polygon[i], polygon[(i + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum::<f32>()
        / 2.0
}

/// Most walls an arena may have (sensors keep the walls within reach as a 64-bit set).
pub const MAX_WALLS: usize = 64;

/// Default run length of the AutoMoDe foraging work: 120 s at 10 steps/s.
pub const FORAGING_STEPS: u32 = 1200;

impl Mission {
    /// The mission of that name, with its scenario's settings.
    pub fn of(kind: MissionKind) -> Self {
        match kind {
            MissionKind::Foraging => Mission::foraging(),
            MissionKind::Aggregation => Mission::aggregation(),
            MissionKind::GridExploration => Mission::grid_exploration(),
        }
    }

    /// Foraging with two sources (Francesca et al.; `ForagingTwoSpotsLoopFunc`).
    pub fn foraging() -> Self {
        let sources = vec![
            Shape::Disc {
                centre: Vec2::new(0.75, 0.0),
                radius: 0.15,
            },
            Shape::Disc {
                centre: Vec2::new(-0.75, 0.0),
                radius: 0.15,
            },
        ];
        let nest = Shape::HalfPlane {
            normal: Vec2::new(0.0, 1.0),
            offset: -0.6,
        };
        let mut patches: Vec<Patch> = sources
            .iter()
            .map(|&shape| Patch { shape, grey: BLACK })
            .collect();
        patches.push(Patch {
            shape: nest,
            grey: WHITE,
        });
        Mission {
            arena: Arena::dodecagon(),
            floor: Floor {
                background: GREY,
                patches,
            },
            light: Some(Light {
                position: Vec2::new(0.0, -1.25),
                height: 0.75,
                intensity: 5.0,
            }),
            robots: 20,
            placement: Placement::UniformDisc {
                centre: Vec2::new(0.0, 0.0),
                radius: 1.2,
                max_trials: 100,
            },
            steps: FORAGING_STEPS,
            score: ScoreRule::Foraging { sources, nest },
            noise: Noise::ARGOS,
            proximity_rays: ProximityRays::Argos,
            kind: MissionKind::Foraging,
            rab_range: RAB_RANGE,
        }
    }

    /// Aggregation with ambient cues (Results-Transferability, experiment 1): a black disc of
    /// 0.3 m at (0, 0.6) that scores, a white one at (0, −0.6) under the light as a cue; the
    /// range-and-bearing board reaches 0.5 m. Score: robot-steps on the black disc.
    pub fn aggregation() -> Self {
        let target = Shape::Disc {
            centre: Vec2::new(0.0, 0.6),
            radius: 0.3,
        };
        let cue = Shape::Disc {
            centre: Vec2::new(0.0, -0.6),
            radius: 0.3,
        };
        Mission {
            floor: Floor {
                background: GREY,
                patches: vec![
                    Patch {
                        shape: target,
                        grey: BLACK,
                    },
                    Patch {
                        shape: cue,
                        grey: WHITE,
                    },
                ],
            },
            score: ScoreRule::Aggregation { target },
            kind: MissionKind::Aggregation,
            rab_range: 0.5,
            ..Mission::foraging()
        }
    }

    /// Grid exploration (Results-Transferability, experiment 1): a grey floor, the light off, the
    /// range-and-bearing board reaching 0.5 m; the score is minus the cells' ages summed over the
    /// run, over 100 (see [`ScoreRule::GridExploration`]).
    pub fn grid_exploration() -> Self {
        Mission {
            floor: Floor {
                background: GREY,
                patches: Vec::new(),
            },
            light: None,
            score: ScoreRule::GridExploration {
                cells: 10,
                extent: 2.50001,
            },
            kind: MissionKind::GridExploration,
            rab_range: 0.5,
            ..Mission::foraging()
        }
    }

    /// The mission and settings a dump records.
    pub fn record(&self) -> MissionRecord {
        MissionRecord {
            mission: self.kind,
            rab_range: self.rab_range,
            light_intensity: self.light.map_or(0.0, |l| l.intensity),
            wheel_noise: self.noise.wheel_std,
            proximity_noise: self.noise.proximity,
            light_noise: self.noise.light,
            ground_noise: self.noise.ground,
            packet_loss: self.noise.rab_loss,
        }
    }

    /// The grid cells no robot centre can enter: the cells that do not meet the arena's inside
    /// shrunk by a body radius (none for missions without a grid). Exact for convex arenas (the
    /// cell is clipped by every wall's half-plane).
    pub fn unreachable_cells(&self) -> Vec<(u8, u8)> {
        let ScoreRule::GridExploration { cells, extent } = self.score else {
            return Vec::new();
        };
        let side = extent / cells as f32;
        let mut out = Vec::new();
        for row in 0..cells {
            for column in 0..cells {
                let x0 = -extent / 2.0 + column as f32 * side;
                let y0 = -extent / 2.0 + row as f32 * side;
                let mut polygon = vec![
                    Vec2::new(x0, y0),
                    Vec2::new(x0 + side, y0),
                    Vec2::new(x0 + side, y0 + side),
                    Vec2::new(x0, y0 + side),
                ];
                for wall in &self.arena.walls {
                    let r = &wall.rect;
                    // Inside: n·p ≤ n·c − half thickness − body radius.
                    let limit = r.centre.dot(&r.normal) - r.half_thickness - BODY_RADIUS;
                    polygon = clip(&polygon, r.normal, limit);
                }
                if area(&polygon) <= 0.0 {
                    out.push((column, row));
                }
            }
        }
        out
    }

    /// What the unreachable cells cost a run however the robots move: each adds 0 + 1 + … +
    /// (steps − 1) to the objective, so the score is at most minus this (0 without a grid).
    pub fn unreachable_cost(&self) -> f64 {
        let cells = self.unreachable_cells().len() as u64;
        let steps = self.steps as u64;
        (cells * steps * (steps - 1) / 2) as f64 / 100.0
    }

    /// Checks that every number is usable; says which one is not.
    pub fn validate(&self) -> Result<(), MissionError> {
        use MissionError as E;
        if self.robots == 0 {
            return Err(E::NoRobots);
        }
        if self.robots > u16::MAX as usize {
            return Err(E::TooManyRobots(self.robots));
        }
        if self.steps == 0 {
            return Err(E::NoSteps);
        }
        if self.arena.walls.len() > MAX_WALLS {
            return Err(E::TooManyWalls(self.arena.walls.len()));
        }
        for (i, w) in self.arena.walls.iter().enumerate() {
            let r = &w.rect;
            let ok = r.centre.is_finite()
                && r.normal.is_finite()
                && (r.normal.norm() - 1.0).abs() < 1e-3
                && r.half_thickness.is_finite()
                && r.half_thickness > 0.0
                && r.half_length.is_finite()
                && r.half_length > 0.0
                && w.height.is_finite()
                && w.height >= 0.0;
            if !ok {
                return Err(E::BadWall(i));
            }
        }
        if !(self.floor.background.is_finite() && (0.0..=1.0).contains(&self.floor.background)) {
            return Err(E::BadGrey { patch: None });
        }
        for (i, p) in self.floor.patches.iter().enumerate() {
            if !(p.shape.is_valid() && p.grey.is_finite() && (0.0..=1.0).contains(&p.grey)) {
                return Err(E::BadGrey { patch: Some(i) });
            }
        }
        if let Some(l) = &self.light {
            if !(l.position.is_finite()
                && l.height.is_finite()
                && l.intensity.is_finite()
                && l.intensity > 0.0)
            {
                return Err(E::BadLight);
            }
        }
        match self.placement {
            Placement::UniformDisc {
                centre,
                radius,
                max_trials,
            } => {
                if !(centre.is_finite() && radius.is_finite() && radius >= 0.0) || max_trials == 0 {
                    return Err(E::BadPlacement);
                }
            }
        }
        match &self.score {
            ScoreRule::Foraging { sources, nest } => {
                if !sources
                    .iter()
                    .chain(core::iter::once(nest))
                    .all(Shape::is_valid)
                {
                    return Err(E::BadScoreRegion);
                }
            }
            ScoreRule::Aggregation { target } => {
                if !target.is_valid() {
                    return Err(E::BadScoreRegion);
                }
            }
            ScoreRule::GridExploration { cells, extent } => {
                if *cells == 0 || !(extent.is_finite() && *extent > 0.0) {
                    return Err(E::BadScoreRegion);
                }
            }
        }
        if !(self.rab_range.is_finite() && self.rab_range > 0.0 && self.rab_range <= RAB_RANGE) {
            return Err(E::BadRabRange);
        }
        let n = &self.noise;
        let levels = [n.wheel_std, n.proximity, n.light, n.ground];
        if !levels.iter().all(|v| v.is_finite() && *v >= 0.0) || !(0.0..=1.0).contains(&n.rab_loss)
        {
            return Err(E::BadNoise);
        }
        Ok(())
    }
}

/// What is wrong with a mission description.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MissionError {
    NoRobots,
    TooManyRobots(usize),
    NoSteps,
    TooManyWalls(usize),
    BadWall(usize),
    /// Grey level outside [0, 1] or bad shape; `None` is the background.
    BadGrey {
        patch: Option<usize>,
    },
    BadLight,
    BadPlacement,
    BadScoreRegion,
    BadNoise,
    /// Range-and-bearing range not in (0, [`RAB_RANGE`]].
    BadRabRange,
}

impl fmt::Display for MissionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MissionError::NoRobots => write!(f, "mission has no robots"),
            MissionError::TooManyRobots(n) => {
                write!(f, "mission has {n} robots, at most 65535 are supported")
            }
            MissionError::NoSteps => write!(f, "mission run length is 0 steps"),
            MissionError::TooManyWalls(n) => {
                write!(f, "arena has {n} walls, at most {MAX_WALLS} are supported")
            }
            MissionError::BadWall(i) => {
                write!(f, "wall {i} has a non-finite or non-positive dimension")
            }
            MissionError::BadGrey { patch: None } => {
                write!(f, "floor background grey is not in [0, 1]")
            }
            MissionError::BadGrey { patch: Some(i) } => {
                write!(
                    f,
                    "floor patch {i} has a bad shape or a grey level outside [0, 1]"
                )
            }
            MissionError::BadLight => write!(
                f,
                "light has a non-finite position/height or non-positive intensity"
            ),
            MissionError::BadPlacement => {
                write!(f, "placement has a bad centre/radius or zero trials")
            }
            MissionError::BadScoreRegion => write!(f, "score rule has a bad region or grid"),
            MissionError::BadRabRange => {
                write!(f, "range-and-bearing range is not in (0, {RAB_RANGE}] m")
            }
            MissionError::BadNoise => write!(
                f,
                "noise levels must be finite and ≥ 0, packet loss in [0, 1]"
            ),
        }
    }
}

impl std::error::Error for MissionError {}
