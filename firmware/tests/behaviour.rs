//! The six behaviours and the vector-to-wheels rule.

use core::f32::consts::PI;

use pfsm_firmware::behaviour::{
    wheels_from_vector, ActiveBehaviour, Exploration, Turn, WheelSpeeds,
};
use pfsm_firmware::hal::{InfraredReading, Packet};
use pfsm_firmware::reference_model::{Readings, ReferenceModel};
use pfsm_firmware::vector::{Plane as _, Vector2};
use pfsm_firmware::RobotRng;
use pfsm_shared::Behaviour;

const V: f32 = 12.0;

fn close(a: WheelSpeeds, left: f32, right: f32) -> bool {
    (a.left - left).abs() < 1e-4 && (a.right - right).abs() < 1e-4
}

fn model(proximity: [f32; 8], light: [f32; 8], packets: &[Packet]) -> ReferenceModel {
    let ir = InfraredReading { proximity, light };
    let mut m = ReferenceModel::new(1);
    m.update(Readings {
        infrared: Some(&ir),
        ground: None,
        packets: Some(packets),
    });
    m
}

fn run(behaviour: Behaviour, m: &ReferenceModel) -> WheelSpeeds {
    ActiveBehaviour::new(behaviour).run(m, &mut RobotRng::new(0))
}

#[test]
fn vector_to_wheels() {
    // θ = 0: not in (0, π) → (1, cos 0) = straight.
    assert!(close(wheels_from_vector(Vector2::new(2.0, 0.0)), V, V));
    // θ = π: (1, cos π) → spin clockwise.
    assert!(close(wheels_from_vector(Vector2::new(-1.0, 0.0)), V, -V));
    // θ = π/2 (left): (cos, 1) = (0, 1).
    assert!(close(wheels_from_vector(Vector2::new(0.0, 3.0)), 0.0, V));
    // θ = −π/2 (right): (1, 0).
    assert!(close(wheels_from_vector(Vector2::new(0.0, -3.0)), V, 0.0));
    // θ = π/3: (0.5, 1) scaled.
    let w = wheels_from_vector(Vector2::from_polar(1.0, PI / 3.0));
    assert!(close(w, 0.5 * V, V), "{w:?}");
    // θ = 3π/4: (cos, 1) with |cos| < 1 → (−0.707, 1).
    let w = wheels_from_vector(Vector2::from_polar(1.0, 0.75 * PI));
    assert!(close(w, -V * 0.70710677, V), "{w:?}");
    // Zero vector stops.
    assert_eq!(wheels_from_vector(Vector2::ZERO), WheelSpeeds::STOP);
}

#[test]
fn stop() {
    let m = model([0.0; 8], [1.0; 8], &[]);
    assert_eq!(run(Behaviour::Stop, &m), WheelSpeeds::STOP);
}

#[test]
fn phototaxis_follows_light_minus_five_proximity() {
    // Light on the left (sensor at 90°): turn left, (0, vmax).
    let mut light = [0.0; 8];
    light[2] = 0.9;
    let m = model([0.0; 8], light, &[]);
    assert!(close(run(Behaviour::Phototaxis, &m), 0.0, V));
    // Anti-phototaxis: −L points right, (vmax, 0).
    assert!(close(run(Behaviour::AntiPhototaxis, &m), V, 0.0));
}

#[test]
fn phototaxis_without_light_goes_straight() {
    // No light, no obstacle: |v| = 0 < 0.1 → (1, 0).
    let m = model([0.0; 8], [0.1; 8], &[]);
    assert!(close(run(Behaviour::Phototaxis, &m), V, V));
    assert!(close(run(Behaviour::AntiPhototaxis, &m), V, V));
    // A faint obstacle: |5P| = 0.05 < 0.1 → still straight.
    let mut p = [0.0; 8];
    p[2] = 0.01;
    let m = model(p, [0.0; 8], &[]);
    assert!(close(run(Behaviour::Phototaxis, &m), V, V));
}

#[test]
fn phototaxis_is_repelled_by_obstacles() {
    // Light ahead-left (17°), obstacle at 17° of 0.5: v = L − 5P points backwards (θ ≈ π + 17°),
    // outside (0, π) → (1, cos θ) with cos θ ≈ −0.956.
    let mut light = [0.0; 8];
    light[0] = 1.0;
    let mut p = [0.0; 8];
    p[0] = 0.5;
    let m = model(p, light, &[]);
    let w = run(Behaviour::Phototaxis, &m);
    let theta = pfsm_shared::robot::SENSOR_ANGLES[0] + PI;
    assert!(close(w, V, V * libm::cosf(theta)), "{w:?}");
}

#[test]
fn attraction_and_repulsion() {
    // One neighbour on the left at 9 cm: A = α/10 at π/2.
    let packets = [Packet {
        sender: 2,
        range_cm: 9.0,
        bearing: PI / 2.0,
    }];
    let m = model([0.0; 8], [0.0; 8], &packets);
    // att = 3.7 acts as 3: |A| = 0.3 ≥ 0.1 → turn left.
    assert!(close(run(Behaviour::Attraction { att: 3.7 }, &m), 0.0, V));
    // Repulsion: v = −α·A = 3·0.3 at −π/2 → turn right.
    assert!(close(run(Behaviour::Repulsion { rep: 3.2 }, &m), V, 0.0));

    // Far neighbour: α/(1+r) = 1/100 < 0.1 → straight for attraction; repulsion with α = 5
    // has |v| = 5·5/100 = 0.25 → moves away.
    let far = [Packet {
        sender: 2,
        range_cm: 99.0,
        bearing: PI / 2.0,
    }];
    let m = model([0.0; 8], [0.0; 8], &far);
    assert!(close(run(Behaviour::Attraction { att: 1.0 }, &m), V, V));
    assert!(close(run(Behaviour::Repulsion { rep: 5.0 }, &m), V, 0.0));
    // With α = 1, |v| = 0.01 → straight: α applied twice matters.
    assert!(close(run(Behaviour::Repulsion { rep: 1.9 }, &m), V, V));
}

#[test]
fn attraction_avoids_obstacles_with_gain_six() {
    // Neighbour ahead at 9 cm with α = 1: A = 0.1 ahead; obstacle at 90° of 0.1: −6P = 0.6 right.
    let packets = [Packet {
        sender: 2,
        range_cm: 9.0,
        bearing: 0.001,
    }];
    let mut p = [0.0; 8];
    p[2] = 0.1;
    let m = model(p, [0.0; 8], &packets);
    let w = run(Behaviour::Attraction { att: 1.0 }, &m);
    let v = Vector2::new(0.1 * libm::cosf(0.001), 0.1 * libm::sinf(0.001) - 0.6);
    assert!(close(w, V, V * v.x / v.norm()), "{w:?}");
}

fn obstacle_at(index: usize, value: f32) -> ReferenceModel {
    let mut p = [0.0; 8];
    p[index] = value;
    model(p, [0.0; 8], &[])
}

#[test]
fn exploration_walks_and_turns_away() {
    let clear = obstacle_at(0, 0.0);
    let mut rng = RobotRng::new(42);
    let mut b = ActiveBehaviour::new(Behaviour::Exploration { rwm: 5.0 });
    assert!(close(b.run(&clear, &mut rng), V, V));
    assert_eq!(b.exploration(), Exploration::RandomWalk);

    // Obstacle front-left (17°, angle ≥ 0): turn RIGHT; wheels stay forward on detection.
    let left = obstacle_at(0, 0.5);
    let mut probe = rng.clone();
    let k = probe.below(5) as i32;
    assert!(close(b.run(&left, &mut rng), V, V));
    assert_eq!(
        b.exploration(),
        Exploration::Avoid {
            steps: k,
            turn: Turn::Right
        }
    );
    // It turns max(1, k) steps, whatever it sees meanwhile.
    for _ in 0..k.max(1) {
        assert!(close(b.run(&clear, &mut rng), V, -V));
    }
    assert_eq!(b.exploration(), Exploration::RandomWalk);
    assert!(close(b.run(&clear, &mut rng), V, V));
}

#[test]
fn exploration_turn_direction_and_field_of_view() {
    let mut rng = RobotRng::new(1);
    // Front-right obstacle (343° = −17°): angle < 0 → LEFT.
    let mut b = ActiveBehaviour::new(Behaviour::Exploration { rwm: 100.0 });
    b.run(&obstacle_at(7, 0.5), &mut rng);
    assert!(matches!(
        b.exploration(),
        Exploration::Avoid {
            turn: Turn::Left,
            ..
        }
    ));
    // Sensor at 90° is on the edge of [−π/2, π/2]: counts as ahead, as in double precision.
    let mut b = ActiveBehaviour::new(Behaviour::Exploration { rwm: 100.0 });
    b.run(&obstacle_at(2, 0.5), &mut rng);
    assert!(matches!(b.exploration(), Exploration::Avoid { .. }));
    // Behind (150°) or too weak (0.09): keep walking, no draw.
    for m in [obstacle_at(3, 0.9), obstacle_at(0, 0.09)] {
        let mut b = ActiveBehaviour::new(Behaviour::Exploration { rwm: 100.0 });
        let before = rng.clone().below(1 << 20);
        b.run(&m, &mut rng);
        assert_eq!(b.exploration(), Exploration::RandomWalk);
        assert_eq!(
            rng.clone().below(1 << 20),
            before,
            "no draw without obstacle"
        );
    }
}

#[test]
fn exploration_with_rwm_one_turns_one_step_and_reset_walks() {
    let mut rng = RobotRng::new(3);
    let mut b = ActiveBehaviour::new(Behaviour::Exploration { rwm: 1.0 });
    b.run(&obstacle_at(0, 0.5), &mut rng);
    // Uniform in 0..1 is 0: turns max(1, 0) = 1 step.
    assert_eq!(
        b.exploration(),
        Exploration::Avoid {
            steps: 0,
            turn: Turn::Right
        }
    );
    let clear = obstacle_at(0, 0.0);
    assert!(close(b.run(&clear, &mut rng), V, -V));
    assert!(close(b.run(&clear, &mut rng), V, V));

    b.run(&obstacle_at(0, 0.5), &mut rng);
    b.reset();
    assert_eq!(b.exploration(), Exploration::RandomWalk);
}
