//! The simulated swarm: robot poses, wheel commands, the random streams and the score.

use crate::geometry::{ArenaVector as _, Rect, Vec2};
use crate::grid::Grid;
use crate::mission::{Mission, MissionError, Placement, ScoreRule};
use crate::model::PROXIMITY_RING_RADIUS;
use crate::neighbourhood::Neighbourhood;
use crate::rng::{Losses, Purpose, Stream};
use crate::sensors::SensorReadings;
use core::fmt;
use pfsm_shared::robot::{
    BODY_RADIUS, GROUND_SENSOR_OFFSETS, PROXIMITY_SENSORS, RAB_RANGE, SENSOR_ANGLES,
};

/// Where a robot is: centre in metres, heading in radians counter-clockwise from +x, (−π, π].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose {
    pub position: Vec2,
    pub heading: f32,
}

/// Why the world refused a request.
#[derive(Clone, Debug, PartialEq)]
pub enum SimError {
    Mission(MissionError),
    /// No collision-free pose found for `robot` within the placement's trials.
    Placement {
        robot: usize,
        trials: u32,
    },
    RobotOutOfRange {
        robot: usize,
        robots: usize,
    },
    NonFiniteSpeed {
        robot: usize,
    },
    NonFinitePose {
        robot: usize,
    },
    /// The requested pose would overlap a wall or another robot.
    PoseBlocked {
        robot: usize,
    },
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Mission(e) => write!(f, "invalid mission: {e}"),
            SimError::Placement { robot, trials } => {
                write!(
                    f,
                    "no collision-free start pose for robot {robot} in {trials} trials"
                )
            }
            SimError::RobotOutOfRange { robot, robots } => {
                write!(f, "robot {robot} does not exist (the swarm has {robots})")
            }
            SimError::NonFiniteSpeed { robot } => {
                write!(f, "wheel speed for robot {robot} is not finite")
            }
            SimError::NonFinitePose { robot } => write!(f, "pose for robot {robot} is not finite"),
            SimError::PoseBlocked { robot } => {
                write!(f, "pose for robot {robot} overlaps a wall or another robot")
            }
        }
    }
}

impl std::error::Error for SimError {}

impl From<MissionError> for SimError {
    fn from(e: MissionError) -> Self {
        SimError::Mission(e)
    }
}

/// A wall prepared for fast queries: its box and the offset of its inner face along its normal.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WallShape {
    pub(crate) rect: Rect,
    pub(crate) height: f32,
    /// `p · normal` of the face nearest the origin.
    inner: f32,
}

impl WallShape {
    /// Distance from `p` to the plane of the wall's inner face (negative beyond it): no part of the
    /// wall is closer than this.
    #[inline]
    pub(crate) fn plane_distance(&self, p: Vec2) -> f32 {
        self.inner - p.dot(&self.rect.normal)
    }
}

/// Slack added to [`World::wall_clearance`] tests so that rounding can never make a skipped wall
/// one the exact per-wall test would have kept (f32 errors here are ~1e-7 m).
pub(crate) const CLEARANCE_SLACK: f32 = 1e-4;

/// [`World::clear_of_walls`] for walls whose smallest inner-face offset is `inner_min`.
#[inline]
pub(crate) fn clear_of_walls(inner_min: f32, p: Vec2, reach: f32) -> bool {
    inner_min - p.norm() > reach + CLEARANCE_SLACK
}

/// Random streams, one per purpose.
#[derive(Clone, Debug)]
pub(crate) struct Streams {
    pub(crate) wheels: Stream,
    pub(crate) proximity: Stream,
    pub(crate) light: Stream,
    pub(crate) ground: Stream,
    /// Range-and-bearing message losses.
    pub(crate) rab: Losses,
}

/// Cell of the fine grid used for contacts.
pub(crate) const FINE_CELL: f32 =
    PROXIMITY_RING_RADIUS + crate::model::PROXIMITY_RANGE + BODY_RADIUS;
/// Cell of the coarse grid and reach of the neighbourhood: range-and-bearing range plus a body
/// (everything that can block a message); every other sensor reaches less far.
pub(crate) const COARSE_CELL: f32 = RAB_RANGE + BODY_RADIUS;

/// The arena with its swarm, stepped at 10 Hz.
#[derive(Clone, Debug)]
pub struct World {
    pub(crate) mission: Mission,
    pub(crate) walls: Vec<WallShape>,
    /// Smallest inner-face offset of any wall (`+∞` without walls): a wall's plane distance from
    /// `p` is at least this minus `|p|`, which lets sensors and contacts skip all walls at once
    /// for robots far from every wall.
    pub(crate) inner_min: f32,
    /// Walls (bit set) with the light beyond their inner face.
    pub(crate) light_walls: u64,
    /// Smallest inner-face offset of the other walls (`+∞` if none): a robot closer to the origin
    /// than this is, like the light, inside each of them, so none of them can block its view.
    pub(crate) light_inner_min: f32,
    /// Proximity ray directions in the body frame.
    pub(crate) ray_dirs: [Vec2; PROXIMITY_SENSORS],
    /// Distance of the farthest ground sensor from the robot's centre.
    pub(crate) ground_sensor_reach: f32,
    /// Light sensor directions in (−π, π].
    pub(crate) light_angles: [f32; PROXIMITY_SENSORS],
    pub(crate) pos: Vec<Vec2>,
    pub(crate) heading: Vec<f32>,
    /// cos and sin of `heading`.
    pub(crate) facing: Vec<Vec2>,
    /// Commanded wheel speeds (left, right), cm/s.
    pub(crate) wheels: Vec<(f32, f32)>,
    pub(crate) fine: Grid,
    pub(crate) near: Neighbourhood,
    pub(crate) streams: Streams,
    carrying: Vec<bool>,
    /// What each robot earned of the score (foraging: objects delivered; aggregation: steps on
    /// the target; grid exploration: nothing, the score is the swarm's), for checking reward
    /// detection.
    deliveries: Vec<u32>,
    /// Grid exploration: each cell's age, row by row, and the objective so far.
    cell_ages: Vec<u32>,
    objective: u64,
    score: f64,
    steps_done: u32,
    /// The sensors simulated ([`World::sense_only`]).
    pub(crate) senses: Senses,
    pub(crate) scratch: Scratch,
}

/// Which sensors a world simulates besides the proximity ring (all, unless told otherwise). Each
/// sensor draws its noise from its own stream, so leaving one out changes no other reading; the
/// readings of one left out are zeros (no light, a black floor, no packets).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Senses {
    pub light: bool,
    pub ground: bool,
    pub packets: bool,
}

impl Senses {
    pub const ALL: Senses = Senses {
        light: true,
        ground: true,
        packets: true,
    };
}

impl Default for Senses {
    fn default() -> Self {
        Senses::ALL
    }
}

/// Buffers reused between steps so a step does not allocate.
#[derive(Clone, Debug, Default)]
pub(crate) struct Scratch {
    pub(crate) prev_pos: Vec<Vec2>,
    pub(crate) prev_heading: Vec<f32>,
    pub(crate) moved: Vec<Vec2>,
    pub(crate) pairs: Vec<(u32, u32)>,
    pub(crate) near_walls: Vec<(u32, u32)>,
    pub(crate) light: LightPass,
}

/// Per robot, what the light pass of sensing computes before the readings (see
/// `World::sense_light_all`).
#[derive(Clone, Debug, Default)]
pub(crate) struct LightPass {
    /// The vector to the light, by component.
    pub(crate) x: Vec<f32>,
    pub(crate) y: Vec<f32>,
    /// Intensity before the angle factor (0 if the light is hidden).
    pub(crate) base: Vec<f32>,
    /// Direction of the light in the robot's frame.
    pub(crate) bearing: Vec<f32>,
}

impl LightPass {
    /// Room for `robots` robots (every entry is written before it is read; after the first step
    /// the lengths are already right).
    pub(crate) fn resize(&mut self, robots: usize) {
        for column in [&mut self.x, &mut self.y, &mut self.base, &mut self.bearing] {
            column.resize(robots, 0.0);
        }
    }
}

impl World {
    /// Builds the world and places the swarm with the mission's placement rule.
    pub fn new(mission: Mission, seed: u64) -> Result<Self, SimError> {
        mission.validate()?;
        let walls: Vec<WallShape> = mission
            .arena
            .walls
            .iter()
            .map(|w| WallShape {
                rect: w.rect,
                height: w.height,
                inner: w.rect.centre.dot(&w.rect.normal) - w.rect.half_thickness,
            })
            .collect();
        let inner_min = walls.iter().map(|w| w.inner).fold(f32::INFINITY, f32::min);
        // Walls with the light beyond their inner face: the only ones that can stand between the
        // light and a robot inside every other wall's inner face.
        let (light_walls, light_inner_min) = mission.light.map_or((0, f32::INFINITY), |light| {
            walls
                .iter()
                .enumerate()
                .fold((0u64, f32::INFINITY), |(set, min), (k, w)| {
                    if w.plane_distance(light.position) <= CLEARANCE_SLACK {
                        (set | 1 << k, min)
                    } else {
                        (set, min.min(w.inner))
                    }
                })
        });
        let extent = mission.arena.extent().max(1.0) + 0.1;
        let n = mission.robots;
        let mut world = World {
            ray_dirs: mission.proximity_rays.angles().map(Vec2::from_angle),
            light_angles: SENSOR_ANGLES.map(crate::geometry::normalize_angle),
            ground_sensor_reach: GROUND_SENSOR_OFFSETS
                .iter()
                .map(|&(x, y)| Vec2::new(x, y).norm())
                .fold(0.0, f32::max),
            walls,
            inner_min,
            light_walls,
            light_inner_min,
            pos: Vec::with_capacity(n),
            heading: Vec::with_capacity(n),
            facing: Vec::with_capacity(n),
            wheels: vec![(0.0, 0.0); n],
            fine: Grid::new(extent, FINE_CELL),
            near: Neighbourhood::new(Grid::new(extent, COARSE_CELL), COARSE_CELL),
            streams: Streams {
                wheels: Stream::new(seed, Purpose::Wheels),
                proximity: Stream::new(seed, Purpose::Proximity),
                light: Stream::new(seed, Purpose::Light),
                ground: Stream::new(seed, Purpose::Ground),
                rab: Losses::new(
                    Stream::new(seed, Purpose::RangeAndBearing),
                    mission.noise.rab_loss,
                ),
            },
            carrying: vec![false; n],
            deliveries: vec![0; n],
            cell_ages: match mission.score {
                ScoreRule::GridExploration { cells, .. } => {
                    vec![0; cells as usize * cells as usize]
                }
                _ => Vec::new(),
            },
            objective: 0,
            score: 0.0,
            steps_done: 0,
            senses: Senses::ALL,
            scratch: Scratch::default(),
            mission,
        };
        world.place_swarm(seed)?;
        world.refresh_indices();
        Ok(world)
    }

    fn place_swarm(&mut self, seed: u64) -> Result<(), SimError> {
        let mut rng = Stream::new(seed, Purpose::Placement);
        let Placement::UniformDisc {
            centre,
            radius,
            max_trials,
        } = self.mission.placement;
        for robot in 0..self.mission.robots {
            let mut placed = false;
            for _ in 0..max_trials {
                let (mut a, mut b) = (rng.unit(), rng.unit());
                if b < a {
                    core::mem::swap(&mut a, &mut b);
                }
                let angle = if b > 0.0 {
                    core::f32::consts::TAU * a / b
                } else {
                    0.0
                };
                let p = centre + Vec2::from_angle(angle) * (b * radius);
                let heading = crate::geometry::normalize_angle(rng.unit() * core::f32::consts::TAU);
                if self.is_free(p, robot, robot) {
                    self.pos.push(p);
                    self.heading.push(heading);
                    self.facing.push(Vec2::from_angle(heading));
                    placed = true;
                    break;
                }
            }
            if !placed {
                return Err(SimError::Placement {
                    robot,
                    trials: max_trials,
                });
            }
        }
        Ok(())
    }

    /// Whether a body at `p` touches no wall and none of robots `0..others` other than `skip`.
    fn is_free(&self, p: Vec2, others: usize, skip: usize) -> bool {
        let clear_of_walls = self.walls.iter().all(|w| w.rect.distance(p) >= BODY_RADIUS);
        let min = 2.0 * BODY_RADIUS;
        clear_of_walls
            && self.pos[..others]
                .iter()
                .enumerate()
                .all(|(j, q)| j == skip || (*q - p).norm_squared() >= min * min)
    }

    /// Whether every wall's plane lies farther than `reach` from `p` (so no wall can be within
    /// `reach`), decided without looking at the walls one by one.
    #[inline]
    pub(crate) fn clear_of_walls(&self, p: Vec2, reach: f32) -> bool {
        clear_of_walls(self.inner_min, p, reach)
    }

    /// Recomputes who is near whom after robots moved.
    pub(crate) fn refresh_indices(&mut self) {
        self.near.rebuild(&self.pos);
    }

    pub(crate) fn check_robot(&self, robot: usize) -> Result<(), SimError> {
        if robot < self.pos.len() {
            Ok(())
        } else {
            Err(SimError::RobotOutOfRange {
                robot,
                robots: self.pos.len(),
            })
        }
    }

    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    /// Number of robots.
    pub fn robots(&self) -> usize {
        self.pos.len()
    }

    /// Commands the wheel speeds (cm/s) used by the following steps; wheel noise is drawn per step.
    pub fn set_wheels(
        &mut self,
        robot: usize,
        left_cm_s: f32,
        right_cm_s: f32,
    ) -> Result<(), SimError> {
        self.check_robot(robot)?;
        if !(left_cm_s.is_finite() && right_cm_s.is_finite()) {
            return Err(SimError::NonFiniteSpeed { robot });
        }
        self.wheels[robot] = (left_cm_s, right_cm_s);
        Ok(())
    }

    /// Moves a robot (for scripted scenarios); refused if the body would overlap anything.
    pub fn set_pose(&mut self, robot: usize, pose: Pose) -> Result<(), SimError> {
        self.check_robot(robot)?;
        if !(pose.position.is_finite() && pose.heading.is_finite()) {
            return Err(SimError::NonFinitePose { robot });
        }
        if !self.is_free(pose.position, self.pos.len(), robot) {
            return Err(SimError::PoseBlocked { robot });
        }
        let heading = crate::geometry::normalize_angle(pose.heading);
        self.pos[robot] = pose.position;
        self.heading[robot] = heading;
        self.facing[robot] = Vec2::from_angle(heading);
        self.refresh_indices();
        Ok(())
    }

    /// Poses in robot id order.
    pub fn poses(&self) -> impl ExactSizeIterator<Item = Pose> + '_ {
        self.pos
            .iter()
            .zip(&self.heading)
            .map(|(&position, &heading)| Pose { position, heading })
    }

    pub fn pose(&self, robot: usize) -> Result<Pose, SimError> {
        self.check_robot(robot)?;
        Ok(Pose {
            position: self.pos[robot],
            heading: self.heading[robot],
        })
    }

    /// Simulates only `senses` from now on: for runs whose controllers read nothing else (see
    /// [`Senses`]).
    pub fn sense_only(&mut self, senses: Senses) {
        self.senses = senses;
    }

    /// Readings of every robot, in id order (same numbers as calling [`World::sense`] for each).
    pub fn sense_all(&mut self, out: &mut Vec<SensorReadings>) {
        out.resize_with(self.pos.len(), SensorReadings::default);
        self.sense_swarm(out);
    }

    /// Readings of one robot at the current poses. Each call draws sensor noise, so call it once per
    /// robot per step.
    pub fn sense(&mut self, robot: usize, out: &mut SensorReadings) -> Result<(), SimError> {
        self.check_robot(robot)?;
        self.sense_robot(robot, out);
        Ok(())
    }

    /// One control period (0.1 s): move every robot, resolve contacts, update the score.
    pub fn step(&mut self) {
        self.advance();
        self.refresh_indices();
        self.update_score();
        self.steps_done += 1;
    }

    fn update_score(&mut self) {
        match &self.mission.score {
            ScoreRule::Foraging { sources, nest } => {
                let robots = self.pos.iter().zip(self.carrying.iter_mut());
                for ((p, carrying), delivered) in robots.zip(self.deliveries.iter_mut()) {
                    if sources.iter().any(|s| s.contains(*p)) {
                        *carrying = true;
                    } else if *carrying && nest.contains(*p) {
                        self.score += 1.0;
                        *delivered += 1;
                        *carrying = false;
                    }
                }
            }
            ScoreRule::Aggregation { target } => {
                for (p, earned) in self.pos.iter().zip(self.deliveries.iter_mut()) {
                    if target.contains(*p) {
                        self.score += 1.0;
                        *earned += 1;
                    }
                }
            }
            rule @ ScoreRule::GridExploration { cells, .. } => {
                let cells = *cells as usize;
                for p in &self.pos {
                    if let Some((column, row)) = rule.cell_of(*p) {
                        self.cell_ages[row as usize * cells + column as usize] = 0;
                    }
                }
                let total: u64 = self.cell_ages.iter().map(|&a| a as u64).sum();
                self.objective += total;
                for age in &mut self.cell_ages {
                    *age += 1;
                }
                self.score = -(self.objective as f64) / 100.0;
            }
        }
    }

    /// The mission's score so far.
    pub fn score(&self) -> f64 {
        self.score
    }

    /// What each robot earned so far (id order): foraging's objects delivered, aggregation's steps
    /// on the target; they sum to the score. Zero for grid exploration, whose score no robot earns.
    pub fn deliveries(&self) -> &[u32] {
        &self.deliveries
    }

    /// Steps taken since placement.
    pub fn steps_done(&self) -> u32 {
        self.steps_done
    }

    /// Whether the mission's run length has been reached.
    pub fn is_finished(&self) -> bool {
        self.steps_done >= self.mission.steps
    }
}
