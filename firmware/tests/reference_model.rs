//! Reference model 1.2 aggregation.

use core::f32::consts::PI;

use pfsm_firmware::hal::{InfraredReading, Packet};
use pfsm_firmware::reference_model::{Readings, ReferenceModel, PACKET_LIFETIME};
use pfsm_firmware::vector::Plane as _;
use pfsm_shared::robot::SENSOR_ANGLES;
use pfsm_shared::Ground;

const ME: u16 = 1;

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() < 1e-5
}

fn infrared(proximity: [f32; 8], light: [f32; 8]) -> InfraredReading {
    InfraredReading { proximity, light }
}

fn with_infrared(ir: &InfraredReading) -> ReferenceModel {
    let mut m = ReferenceModel::new(ME);
    m.update(Readings {
        infrared: Some(ir),
        ..Readings::default()
    });
    m
}

#[test]
fn proximity_sums_sensor_vectors_and_caps_length() {
    // One sensor at 0.4: P = 0.4 at that sensor's angle.
    let mut p = [0.0; 8];
    p[1] = 0.4;
    let m = with_infrared(&infrared(p, [0.0; 8]));
    assert!(close(m.proximity().norm(), 0.4));
    assert!(close(m.proximity().polar_angle(), SENSOR_ANGLES[1]));

    // Two front sensors (17°, 343°) at 0.8: sum ≈ 1.53 straight ahead, capped at 1.
    let mut p = [0.0; 8];
    p[0] = 0.8;
    p[7] = 0.8;
    let m = with_infrared(&infrared(p, [0.0; 8]));
    assert!(close(m.proximity().norm(), 1.0));
    assert!(
        m.proximity().polar_angle().abs() < 1e-3,
        "{}",
        m.proximity().polar_angle()
    );

    // Nothing seen: zero vector.
    let m = with_infrared(&infrared([0.0; 8], [0.0; 8]));
    assert_eq!(m.proximity().norm(), 0.0);
}

#[test]
fn proximity_angle_is_signed() {
    let mut p = [0.0; 8];
    p[6] = 0.5; // 310° = −50°
    let m = with_infrared(&infrared(p, [0.0; 8]));
    assert!(close(
        m.proximity().polar_angle(),
        SENSOR_ANGLES[6] - 2.0 * PI
    ));
}

#[test]
fn light_is_unit_when_any_sensor_exceeds_threshold() {
    let mut l = [0.0; 8];
    l[2] = 0.25;
    l[3] = 0.1;
    let m = with_infrared(&infrared([0.0; 8], l));
    assert!(close(m.light().norm(), 1.0));
    let sum_angle = libm::atan2f(
        0.25 * libm::sinf(SENSOR_ANGLES[2]) + 0.1 * libm::sinf(SENSOR_ANGLES[3]),
        0.25 * libm::cosf(SENSOR_ANGLES[2]) + 0.1 * libm::cosf(SENSOR_ANGLES[3]),
    );
    assert!(close(m.light().polar_angle(), sum_angle));

    // 0.2 exactly is not above the threshold: no light.
    let m = with_infrared(&infrared([0.0; 8], [0.2; 8]));
    assert_eq!(m.light().norm(), 0.0);
}

fn ground_after(history: &[[f32; 3]]) -> ReferenceModel {
    let mut m = ReferenceModel::new(ME);
    for &g in history {
        m.update(Readings {
            ground: Some(g),
            ..Readings::default()
        });
    }
    m
}

#[test]
fn ground_vote_over_five_steps() {
    // 11 black values out of 15 → black.
    let black = [0.0, 0.0, 0.0];
    let grey = [0.5, 0.5, 0.5];
    let m = ground_after(&[black, black, black, [0.0, 0.0, 0.5], grey]);
    assert_eq!(m.ground(), 0.0);
    assert_eq!(m.observation().ground, Ground::Black);
    // 10 black values only → grey.
    let m = ground_after(&[black, black, black, [0.0, 0.5, 0.5], grey]);
    assert_eq!(m.ground(), 0.5);
    // 12 white → white.
    let white = [0.9, 0.9, 0.9];
    let m = ground_after(&[grey, white, white, white, white]);
    assert_eq!(m.ground(), 1.0);
    assert_eq!(m.observation().ground, Ground::White);
    // Thresholds are strict: 0.03 is not black, 0.85 not white.
    let m = ground_after(&[[0.03; 3]; 5]);
    assert_eq!(m.ground(), 0.5);
    let m = ground_after(&[[0.85; 3]; 5]);
    assert_eq!(m.ground(), 0.5);
}

#[test]
fn ground_vote_forgets_older_steps_and_needs_four_steps() {
    let black = [0.0; 3];
    let white = [1.0; 3];
    // Three black steps: 9 values cannot exceed 10 → grey, as the C++ deque gives.
    assert_eq!(ground_after(&[black, black, black]).ground(), 0.5);
    // The fourth makes 12.
    assert_eq!(ground_after(&[black, black, black, black]).ground(), 0.0);
    // Five white steps push the black ones out.
    let m = ground_after(&[
        black, black, black, black, black, white, white, white, white, white,
    ]);
    assert_eq!(m.ground(), 1.0);
    // 3 white steps after 5 black: window has 2 black (6) and 3 white (9) → grey.
    let m = ground_after(&[black, black, black, black, black, white, white, white]);
    assert_eq!(m.ground(), 0.5);
}

fn packet(sender: u16, range_cm: f32, bearing: f32) -> Packet {
    Packet {
        sender,
        range_cm,
        bearing,
    }
}

fn hear(m: &mut ReferenceModel, packets: &[Packet]) {
    m.update(Readings {
        packets: Some(packets),
        ..Readings::default()
    });
}

#[test]
fn neighbours_are_distinct_senders_other_than_self() {
    let mut m = ReferenceModel::new(ME);
    hear(
        &mut m,
        &[
            packet(5, 10.0, 0.3),
            packet(5, 20.0, 0.4),
            packet(7, 10.0, -1.0),
            packet(ME, 1.0, 1.0),
        ],
    );
    assert_eq!(m.neighbours(), 2);
    // A new sender's zero-bearing packet is invalid; a later valid one counts.
    hear(&mut m, &[packet(9, 10.0, 0.0)]);
    assert_eq!(m.neighbours(), 0);
    hear(&mut m, &[packet(9, 10.0, 0.0), packet(9, 10.0, 0.5)]);
    assert_eq!(m.neighbours(), 1);
    hear(&mut m, &[]);
    assert_eq!(m.neighbours(), 0);
}

#[test]
fn attraction_sums_buffered_packets_with_lifetime() {
    let mut m = ReferenceModel::new(ME);
    // Sender 5 twice in one step: the later packet replaces the earlier one.
    hear(
        &mut m,
        &[packet(5, 50.0, PI / 2.0), packet(5, 9.0, PI / 2.0)],
    );
    let a = m.attraction(3.0);
    assert!(close(a.norm(), 3.0 / 10.0), "{a:?}");
    assert!(close(a.polar_angle(), PI / 2.0));
    // The packet stays for the step it was heard in and PACKET_LIFETIME more.
    for _ in 0..PACKET_LIFETIME {
        hear(&mut m, &[]);
        assert!(close(m.attraction(3.0).norm(), 0.3));
    }
    hear(&mut m, &[]);
    assert_eq!(m.attraction(3.0).norm(), 0.0);
}

#[test]
fn attraction_keeps_several_messages_of_one_robot_across_steps() {
    let mut m = ReferenceModel::new(ME);
    hear(&mut m, &[packet(5, 1.0, 0.0001)]);
    hear(&mut m, &[packet(5, 1.0, 0.0001)]);
    // Two buffered messages of α/(1+1) each, straight ahead.
    let a = m.attraction(2.0);
    assert!(close(a.x, 2.0), "{a:?}");
    // Opposite bearings cancel.
    let mut m = ReferenceModel::new(ME);
    hear(
        &mut m,
        &[packet(5, 4.0, PI / 2.0), packet(6, 4.0, -PI / 2.0)],
    );
    assert!(m.attraction(5.0).norm() < 1e-6);
}

#[test]
fn a_failed_device_keeps_its_last_reading() {
    let mut p = [0.0; 8];
    p[0] = 0.5;
    let ir = infrared(p, [0.0; 8]);
    let mut m = ReferenceModel::new(ME);
    m.update(Readings {
        infrared: Some(&ir),
        ground: Some([0.0; 3]),
        packets: Some(&[packet(4, 1.0, 1.0)]),
    });
    let before = (m.proximity(), m.neighbours());
    m.update(Readings::default());
    assert_eq!((m.proximity(), m.neighbours()), before);
}

#[test]
fn sensor_directions_match_the_shared_angles() {
    use pfsm_firmware::reference_model::SENSOR_ANGLE_DIVISORS;
    for (d, a) in SENSOR_ANGLE_DIVISORS.iter().zip(SENSOR_ANGLES) {
        assert!(((core::f64::consts::PI / d) as f32 - a).abs() < 1e-6);
    }
    // The 90° sensor alone points (just) ahead, as in double precision.
    let mut p = [0.0; 8];
    p[2] = 0.5;
    let m = with_infrared(&infrared(p, [0.0; 8]));
    assert!(m.proximity().x > 0.0);
}
