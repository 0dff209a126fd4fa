//! Behaviour of the simulated arena at known poses, over long random runs, and of the score rule.

use core::f32::consts::{FRAC_PI_2, PI};
use pfsm_shared::robot::{BODY_RADIUS, SENSOR_ANGLES};
use sim_hal::ArenaVector as _;
use sim_hal::*;

/// A noise-free foraging mission with `robots` robots.
fn exact(robots: usize) -> Mission {
    Mission {
        robots,
        noise: Noise::NONE,
        ..Mission::foraging()
    }
}

fn world(mission: Mission) -> World {
    World::new(mission, 1).expect("valid mission")
}

/// Moves robots to `poses` in order, parking the rest far apart along the north wall.
fn arrange(w: &mut World, poses: &[(f32, f32, f32)]) {
    for r in 0..w.robots() {
        let park = Vec2::new(-1.0 + 0.1 * r as f32, 1.1);
        // Park first so that the arranged poses are free.
        w.set_pose(
            r,
            Pose {
                position: park,
                heading: 0.0,
            },
        )
        .expect("parking");
    }
    for (r, &(x, y, h)) in poses.iter().enumerate() {
        w.set_pose(
            r,
            Pose {
                position: Vec2::new(x, y),
                heading: h,
            },
        )
        .expect("free pose");
    }
}

fn read(w: &mut World, robot: usize) -> SensorReadings {
    let mut s = SensorReadings::default();
    w.sense(robot, &mut s).unwrap();
    s
}

/// Distance along a ray from `start` in direction `dir` to a circle, computed independently.
fn ray_circle(start: (f32, f32), dir: (f32, f32), c: (f32, f32), r: f32) -> Option<f32> {
    let (fx, fy) = (start.0 - c.0, start.1 - c.1);
    let b = fx * dir.0 + fy * dir.1;
    let cc = fx * fx + fy * fy - r * r;
    let disc = b * b - cc;
    (disc >= 0.0)
        .then(|| -b - disc.sqrt())
        .filter(|t| *t >= 0.0)
}

#[test]
fn floor_colours_at_known_points() {
    let floor = Mission::foraging().floor;
    assert_eq!(floor.grey_at(Vec2::new(0.75, 0.0)), BLACK);
    assert_eq!(floor.grey_at(Vec2::new(-0.75, 0.149)), BLACK);
    assert_eq!(floor.grey_at(Vec2::new(-0.75, 0.151)), GREY);
    assert_eq!(floor.grey_at(Vec2::new(0.0, -0.61)), WHITE);
    assert_eq!(floor.grey_at(Vec2::new(0.0, -0.59)), GREY);
    assert_eq!(floor.grey_at(Vec2::new(0.0, 0.0)), GREY);
    assert!((GREY - 0.498).abs() < 1e-3);
}

#[test]
fn arena_walls_and_inside() {
    let a = Arena::dodecagon();
    assert!(a.contains(Vec2::new(0.7, 0.7)));
    assert!(!a.contains(Vec2::new(1.0, 0.75)));
    // Wall centred at 30°: inner face at 1.226 from the origin along that direction.
    let d = Vec2::from_angle(PI / 6.0);
    assert!((a.wall_distance(d * 1.0) - 0.226).abs() < 1e-5);
}

#[test]
fn proximity_sees_a_robot_ahead_with_the_argos_curve() {
    let mut w = world(exact(2));
    arrange(&mut w, &[(0.0, 0.0, 0.0), (0.09, 0.0, 1.0)]);
    let s = read(&mut w, 0);
    let angles = ProximityRays::Argos.angles();
    for (k, &a) in angles.iter().enumerate() {
        let dir = (a.cos(), a.sin());
        let start = (0.036 * dir.0, 0.036 * dir.1);
        let expected = ray_circle(start, dir, (0.09, 0.0), BODY_RADIUS)
            .filter(|d| *d <= 0.05)
            .map_or(0.0, proximity_response);
        assert!(
            (s.proximity[k] - expected).abs() < 1e-5,
            "sensor {k}: {} vs {expected}",
            s.proximity[k]
        );
    }
    // ARGoS' ring is not symmetric about the heading: only the ray at 11.25° meets it, the one at
    // −33.75° passes 5 cm from its centre.
    assert!(s.proximity[0] > 0.3);
    assert_eq!(&s.proximity[1..], &[0.0; 7]);
}

#[test]
fn proximity_rays_at_reference_angles_when_asked() {
    let mut w = world(Mission {
        proximity_rays: ProximityRays::Reference,
        ..exact(2)
    });
    arrange(&mut w, &[(0.0, 0.0, FRAC_PI_2), (0.0, 0.09, 0.0)]);
    let s = read(&mut w, 0);
    for k in [0, 7] {
        let a = SENSOR_ANGLES[k];
        let (c, sn) = (a.cos(), a.sin());
        let d = ray_circle((0.036 * c, 0.036 * sn), (c, sn), (0.09, 0.0), BODY_RADIUS).unwrap();
        assert!((s.proximity[k] - proximity_response(d)).abs() < 1e-5);
        assert!(s.proximity[k] > 0.3, "both front rays (±17°) see it");
    }
}

#[test]
fn proximity_sees_walls() {
    let mut w = world(exact(1));
    let x = 1.226 - 0.036 - 0.02; // ray 0 starts 2 cm (along x) from the inner face
    arrange(&mut w, &[(x, 0.0, 0.0)]);
    let s = read(&mut w, 0);
    let a = PI / 16.0;
    let d = (1.226 - (x + 0.036 * a.cos())) / a.cos();
    assert!(
        (s.proximity[0] - proximity_response(d)).abs() < 1e-4,
        "{} vs {}",
        s.proximity[0],
        proximity_response(d)
    );
    assert_eq!(s.proximity[4], 0.0);
    // In the open: nothing.
    arrange(&mut w, &[(0.0, 0.3, 0.0)]);
    assert_eq!(read(&mut w, 0).proximity, [0.0; 8]);
}

#[test]
fn proximity_noise_stays_in_band() {
    let mut w = world(Mission {
        robots: 2,
        ..Mission::foraging()
    });
    arrange(&mut w, &[(0.0, 0.0, 0.0), (0.09, 0.0, 1.0)]);
    let mut exact_world = world(exact(2));
    arrange(&mut exact_world, &[(0.0, 0.0, 0.0), (0.09, 0.0, 1.0)]);
    let truth = read(&mut exact_world, 0).proximity;
    let mut spread = 0.0f32;
    for _ in 0..200 {
        let s = read(&mut w, 0);
        for (&got, &want) in s.proximity.iter().zip(&truth) {
            let lo = (want - 0.05).max(0.0);
            let hi = (want + 0.05).min(1.0);
            assert!(got >= lo && got <= hi);
            spread = spread.max((got - want).abs());
        }
    }
    assert!(spread > 0.04, "noise is drawn");
}

fn expected_light(x: f32, y: f32, heading: f32) -> [f32; 8] {
    let (dx, dy) = (0.0 - x, -1.25 - y);
    let dist = (dx * dx + dy * dy + 0.75 * 0.75).sqrt() / 5.0;
    let base = (-2.0 * dist).exp();
    let angle = dy.atan2(dx) - heading;
    SENSOR_ANGLES.map(|a| {
        let mut d = (angle - a).rem_euclid(2.0 * PI);
        if d > PI {
            d = 2.0 * PI - d;
        }
        if d < FRAC_PI_2 {
            (base * (1.0 - 2.0 * d / PI)).min(1.0)
        } else {
            0.0
        }
    })
}

#[test]
fn light_readings_at_known_poses() {
    let mut w = world(exact(2));
    for &(x, y, h) in &[(0.0, 0.0, 0.0), (0.5, 0.3, 1.0), (-0.8, -0.9, -2.5)] {
        arrange(&mut w, &[(x, y, h)]);
        let s = read(&mut w, 0);
        let e = expected_light(x, y, h);
        for (k, (got, want)) in s.light.iter().zip(e).enumerate() {
            assert!(
                (got - want).abs() < 1e-4,
                "pose ({x},{y},{h}) sensor {k}: {got} vs {want}"
            );
        }
        assert!(s.light.iter().any(|v| *v > 0.2));
    }
}

#[test]
fn light_is_occluded_by_a_close_robot_only() {
    let mut w = world(exact(2));
    // Right between the robot and the light, close: the ray from the floor passes through it.
    arrange(&mut w, &[(0.0, 0.0, 0.0), (0.0, -0.08, 0.0)]);
    assert_eq!(read(&mut w, 0).light, [0.0; 8]);
    // Far along the same line: the ray has climbed above its 7.6 cm body.
    arrange(&mut w, &[(0.0, 0.0, 0.0), (0.0, -0.5, 0.0)]);
    let seen = read(&mut w, 0).light;
    for (got, want) in seen.iter().zip(expected_light(0.0, 0.0, 0.0)) {
        assert!((got - want).abs() < 1e-6, "{seen:?}");
    }
    assert!(seen.iter().any(|v| *v > 0.2));
    // Next to the south wall: walls never block the light (it is 0.75 m up, they are 8 cm).
    arrange(&mut w, &[(0.0, -1.18, 0.0)]);
    assert!(read(&mut w, 0).light.iter().any(|v| *v > 0.5));
}

#[test]
fn a_wall_blocks_the_light_only_where_the_ray_is_below_its_top() {
    let mut m = exact(1);
    m.light = Some(Light {
        position: Vec2::new(0.0, -2.0),
        height: 0.75,
        intensity: 5.0,
    });
    for wall in &mut m.arena.walls {
        wall.height = 0.3;
    }
    let mut w = world(m);
    // 1 m from the light: the ray meets the south wall 17 cm up.
    arrange(&mut w, &[(0.0, -1.0, 0.0)]);
    assert_eq!(read(&mut w, 0).light, [0.0; 8]);
    // 3 m away it passes the wall 56 cm up.
    arrange(&mut w, &[(0.0, 1.0, 0.0)]);
    assert!(read(&mut w, 0).light.iter().any(|v| *v > 0.2));
}

#[test]
fn ground_readings_left_centre_right() {
    let mut m = exact(1);
    m.floor = Floor {
        background: GREY,
        patches: vec![Patch {
            shape: Shape::HalfPlane {
                normal: Vec2::new(0.0, -1.0),
                offset: -0.005,
            },
            grey: WHITE,
        }],
    };
    let mut w = world(m);
    arrange(&mut w, &[(0.0, 0.0, 0.0)]);
    assert_eq!(read(&mut w, 0).ground, [WHITE, GREY, GREY]);
    let mut w = world(exact(1));
    arrange(&mut w, &[(0.72, 0.0, 0.0)]);
    assert_eq!(read(&mut w, 0).ground, [BLACK; 3]);
    arrange(&mut w, &[(0.0, -0.58, -FRAC_PI_2)]);
    assert_eq!(read(&mut w, 0).ground, [WHITE; 3]);
    arrange(&mut w, &[(0.0, -0.58, FRAC_PI_2)]);
    assert_eq!(read(&mut w, 0).ground, [GREY; 3]);
}

#[test]
fn range_and_bearing_at_known_poses() {
    let mut w = world(exact(3));
    arrange(
        &mut w,
        &[(0.0, 0.0, FRAC_PI_2), (0.3, 0.0, 0.0), (-0.5, 0.5, 0.0)],
    );
    let s = read(&mut w, 0);
    assert_eq!(s.packets.len(), 1, "robot 2 is 0.707 m away: out of range");
    let p = s.packets[0];
    assert_eq!(p.sender, 1);
    assert!((p.range_cm - 23.0).abs() < 1e-4);
    assert!((p.bearing + FRAC_PI_2).abs() < 1e-6);
    let back = read(&mut w, 1).packets;
    assert_eq!(back.len(), 1);
    assert!(
        (back[0].bearing - PI).abs() < 1e-6,
        "behind, normalised to +π: {}",
        back[0].bearing
    );
    // A robot on the line of sight blocks the message.
    arrange(
        &mut w,
        &[(0.0, 0.0, 0.0), (0.3, 0.0, 0.0), (0.15, 0.01, 0.0)],
    );
    let senders: Vec<u16> = read(&mut w, 0).packets.iter().map(|p| p.sender).collect();
    assert_eq!(senders, vec![2]);
    let b = read(&mut w, 0).packets[0].bearing;
    assert!((b - (0.01f32).atan2(0.15)).abs() < 1e-6);
}

#[test]
fn range_and_bearing_loses_packets_at_the_configured_rate() {
    let mut w = world(Mission {
        robots: 2,
        ..Mission::foraging()
    });
    arrange(&mut w, &[(0.0, 0.0, 0.0), (0.3, 0.0, 0.0)]);
    let n = 20_000;
    let received: usize = (0..n).map(|_| read(&mut w, 0).packets.len()).sum();
    let rate = received as f64 / n as f64;
    assert!((rate - 0.15).abs() < 0.01, "{rate}");
}

/// Minimal xorshift for test wheel commands.
struct Commands(u64);
impl Commands {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 40) as f32 / (1u64 << 24) as f32) * 24.0 - 12.0
    }
}

fn assert_no_overlap(w: &World, arena: &Arena, step: usize) {
    let poses: Vec<Pose> = w.poses().collect();
    for (i, a) in poses.iter().enumerate() {
        let dw = arena.wall_distance(a.position);
        assert!(
            dw >= BODY_RADIUS - 1e-5,
            "step {step}: robot {i} in a wall ({dw})"
        );
        assert!(arena.contains(a.position));
        for (j, b) in poses.iter().enumerate().skip(i + 1) {
            let d = (a.position - b.position).norm();
            assert!(
                d >= 2.0 * BODY_RADIUS - 1e-5,
                "step {step}: robots {i} and {j} overlap ({d})"
            );
        }
    }
}

#[test]
fn crowded_swarm_never_overlaps() {
    let mission = Mission {
        robots: 60,
        ..Mission::foraging()
    };
    let arena = mission.arena.clone();
    let mut w = World::new(mission, 42).unwrap();
    let mut cmd = Commands(0x1234_5678);
    for step in 0..10_000 {
        if step % 10 == 0 {
            for r in 0..w.robots() {
                let (l, rr) = (cmd.next(), cmd.next());
                w.set_wheels(r, l, rr).unwrap();
            }
        }
        w.step();
        assert_no_overlap(&w, &arena, step);
    }
}

#[test]
fn fast_robots_do_not_tunnel_through_walls_or_robots() {
    let mission = exact(2);
    let arena = mission.arena.clone();
    let mut w = world(mission);
    arrange(&mut w, &[(0.9, 0.0, 0.0), (0.0, 0.0, 0.0)]);
    w.set_wheels(0, 500.0, 500.0).unwrap(); // 5 m/s: 0.5 m per step
    w.set_wheels(1, 500.0, 500.0).unwrap();
    for step in 0..20 {
        w.step();
        assert_no_overlap(&w, &arena, step);
    }
    // Both end against the east wall (inner face at 1.226), robot 1 touching robot 0.
    let p0 = w.pose(0).unwrap().position;
    let p1 = w.pose(1).unwrap().position;
    assert!((p0.x - (1.226 - BODY_RADIUS)).abs() < 1e-4, "{p0:?}");
    assert!((p1.x - (1.226 - 3.0 * BODY_RADIUS)).abs() < 1e-4, "{p1:?}");
}

#[test]
fn driving_follows_the_differential_drive_arc() {
    let mut w = world(exact(1));
    arrange(&mut w, &[(0.0, 0.0, 0.0)]);
    w.set_wheels(0, 10.0, 10.0).unwrap();
    w.step();
    let p = w.pose(0).unwrap();
    assert!((p.position.x - 0.01).abs() < 1e-6 && p.position.y.abs() < 1e-7);
    // Spin in place: ω = 2·v / L.
    w.set_wheels(0, -5.0, 5.0).unwrap();
    w.step();
    let q = w.pose(0).unwrap();
    assert!((q.heading - 0.01 / 0.053).abs() < 1e-5);
    assert!((q.position - p.position).norm() < 1e-6);
}

fn scripted_score(path: &[(f32, f32)]) -> f64 {
    let mut w = world(exact(1));
    for &(x, y) in path {
        w.set_pose(
            0,
            Pose {
                position: Vec2::new(x, y),
                heading: 0.0,
            },
        )
        .unwrap();
        w.step();
    }
    w.score()
}

#[test]
fn score_counts_source_to_nest_trips() {
    let source = (0.75, 0.0);
    let other_source = (-0.75, 0.05);
    let nest = (0.0, -0.8);
    let open = (0.0, 0.0);
    assert_eq!(scripted_score(&[source, open, nest]), 1.0);
    assert_eq!(scripted_score(&[nest, open, nest, nest]), 0.0);
    assert_eq!(
        scripted_score(&[source, other_source, open, nest, nest]),
        1.0
    );
    assert_eq!(scripted_score(&[source, nest, source, nest]), 2.0);
    assert_eq!(scripted_score(&[open, (0.0, -0.6)]), 0.0);
    assert_eq!(
        scripted_score(&[source, (0.0, -0.6)]),
        1.0,
        "y = −0.6 is in the nest"
    );
}

#[test]
fn placement_is_collision_free_and_in_the_disc() {
    for seed in 0..50 {
        let mission = Mission::foraging();
        let arena = mission.arena.clone();
        let w = World::new(mission, seed).unwrap();
        assert_eq!(w.robots(), 20);
        assert_no_overlap(&w, &arena, 0);
        assert!(w.poses().all(|p| p.position.norm() <= 1.2 + 1e-5));
    }
    let crowded = Mission {
        robots: 2000,
        ..Mission::foraging()
    };
    assert!(matches!(
        World::new(crowded, 0),
        Err(SimError::Placement { .. })
    ));
}

fn trajectory(seed: u64) -> (Vec<Pose>, Vec<SensorReadings>, f64) {
    let mut w = World::new(Mission::foraging(), seed).unwrap();
    let mut cmd = Commands(99);
    let mut readings = Vec::new();
    let mut all = Vec::new();
    for _ in 0..300 {
        w.sense_all(&mut readings);
        all.extend(readings.iter().cloned());
        for r in 0..w.robots() {
            w.set_wheels(r, cmd.next(), cmd.next()).unwrap();
        }
        w.step();
    }
    (w.poses().collect(), all, w.score())
}

#[test]
fn same_seed_same_run() {
    let a = trajectory(7);
    let b = trajectory(7);
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1);
    assert_eq!(a.2, b.2);
    let c = trajectory(8);
    assert_ne!(a.0, c.0);
}

#[test]
fn sense_all_equals_sensing_each_robot() {
    // Sensor by sensor over the swarm (sense_all) against robot by robot (sense), over runs long
    // enough to meet walls, crowds, shadows and delivered messages.
    for seed in [3, 4] {
        let mut a = World::new(Mission::foraging(), seed).unwrap();
        let mut b = a.clone();
        let mut cmd = Commands(seed);
        let mut all = Vec::new();
        let (mut shaded, mut messages) = (0, 0);
        for step in 0..400 {
            a.sense_all(&mut all);
            for (r, expected) in all.iter().enumerate() {
                assert_eq!(
                    &read(&mut b, r),
                    expected,
                    "seed {seed}, step {step}, robot {r}"
                );
                shaded += expected.light.iter().all(|&l| l < 0.06) as usize;
                messages += expected.packets.len();
            }
            for r in 0..a.robots() {
                let (left, right) = (cmd.next(), cmd.next());
                a.set_wheels(r, left, right).unwrap();
                b.set_wheels(r, left, right).unwrap();
            }
            a.step();
            b.step();
        }
        assert!(
            shaded > 0 && messages > 1000,
            "{shaded} dark, {messages} messages"
        );
    }
}

#[test]
fn bad_requests_are_typed_errors() {
    let mut w = world(exact(2));
    assert_eq!(
        w.set_wheels(2, 1.0, 1.0),
        Err(SimError::RobotOutOfRange {
            robot: 2,
            robots: 2
        })
    );
    assert_eq!(
        w.set_wheels(0, f32::NAN, 1.0),
        Err(SimError::NonFiniteSpeed { robot: 0 })
    );
    let p0 = w.pose(0).unwrap();
    assert_eq!(w.set_pose(1, p0), Err(SimError::PoseBlocked { robot: 1 }));
    assert_eq!(
        w.set_pose(
            1,
            Pose {
                position: Vec2::new(0.0, 1.22),
                heading: 0.0
            }
        ),
        Err(SimError::PoseBlocked { robot: 1 })
    );
    let mut s = SensorReadings::default();
    assert!(w.sense(5, &mut s).is_err());
    assert_eq!(
        World::new(
            Mission {
                robots: 0,
                ..Mission::foraging()
            },
            0
        )
        .err(),
        Some(SimError::Mission(MissionError::NoRobots))
    );
    let mut bad = Mission::foraging();
    bad.noise.rab_loss = 1.5;
    assert_eq!(bad.validate(), Err(MissionError::BadNoise));
    bad = Mission::foraging();
    bad.floor.patches[2].grey = 2.0;
    assert_eq!(
        bad.validate(),
        Err(MissionError::BadGrey { patch: Some(2) })
    );
}
