//! The simulated boards answer the real register protocols: the firmware's drivers read back what
//! was loaded, at the boards' resolution, and bus faults reach the drivers as the right errors.

use core::cell::RefCell;
use core::f32::consts::PI;
use std::rc::Rc;

use embedded_hal::i2c::I2c;
use pfsm_firmware::drivers::ground::{self, Calibration, GroundModule};
use pfsm_firmware::drivers::rab::{self, RangeAndBearing, RangeCalibration};
use pfsm_firmware::hal::{DeviceError, GroundSensor, ProximityArray, RabReceiver, Wheels};
use pfsm_shared::trace::FaultKind;
use sim_hal::devices::{Bus, BusFaults, Message, SimI2c, SimInfrared, SimWheels};
use sim_hal::Packet;

fn bus(ground: bool, faults: BusFaults) -> Rc<RefCell<Bus>> {
    Rc::new(RefCell::new(Bus::new(ground, faults, 7)))
}

#[test]
fn ground_module_block_and_driver_round_trip() {
    let b = bus(true, BusFaults::NONE);
    let mut driver = GroundModule::new(SimI2c(b.clone()), Calibration::default());
    for readings in [[0.0, 0.5, 1.0], [0.498, 0.0312, 0.8501], [1.0, 1.0, 0.0]] {
        b.borrow_mut().ground.as_mut().unwrap().load(readings);
        let read = driver.read().unwrap();
        for (r, x) in read.iter().zip(readings) {
            assert!((r - x).abs() <= 0.0005, "{read:?} vs {readings:?}");
            assert_eq!(*r, (x * 1000.0).round() / 1000.0);
        }
    }
    // The raw block as the real module lays it out.
    b.borrow_mut()
        .ground
        .as_mut()
        .unwrap()
        .load([0.25, 0.5, 0.75]);
    let mut block = [0u8; 21];
    SimI2c(b.clone())
        .write_read(0x60, &[0], &mut block)
        .unwrap();
    assert_eq!(&block[0..6], &[0, 250, 1, 244, 2, 238]);
    let raw = driver.read_raw().unwrap();
    assert_eq!(raw.delta, [250, 500, 750]);
    assert_eq!(raw.revision, 1);
    assert_eq!(raw.cliff_delta, [500, 500]);
}

#[test]
fn absent_ground_module_is_reported_absent() {
    let mut driver = GroundModule::new(SimI2c(bus(false, BusFaults::NONE)), Calibration::default());
    let e = driver.read().unwrap_err();
    assert_eq!(e, ground::Error::Absent);
    assert_eq!(e.fault_kind(), FaultKind::Absent);
}

#[test]
fn nacks_and_lost_transactions_become_trace_faults() {
    let nack = BusFaults {
        nack_chance: 1.0,
        ..BusFaults::NONE
    };
    let mut g = GroundModule::new(SimI2c(bus(true, nack)), Calibration::default());
    // Never answered yet: the driver takes the NACK for a missing module.
    assert_eq!(g.read().unwrap_err().fault_kind(), FaultKind::Absent);
    let mut r = RangeAndBearing::new(SimI2c(bus(true, nack)), RangeCalibration::default());
    assert_eq!(r.send(3).unwrap_err().fault_kind(), FaultKind::Nack);
    let lost = BusFaults {
        drop_chance: 1.0,
        ..BusFaults::NONE
    };
    let b = bus(true, lost);
    let mut g = GroundModule::new(SimI2c(b.clone()), Calibration::default());
    assert_eq!(g.read().unwrap_err().fault_kind(), FaultKind::Bus);
    assert_eq!(b.borrow().stats.drops, 1);
}

#[test]
fn range_and_bearing_set_up_send_and_receive() {
    let b = bus(true, BusFaults::NONE);
    let mut driver = RangeAndBearing::new(SimI2c(b.clone()), RangeCalibration::default());
    driver.init(rab::DEFAULT_TX_POWER).unwrap();
    {
        let board = &b.borrow().rab;
        assert_eq!(board.tx_power, 150);
        assert!(board.light_stored && board.on_board_calculation);
        assert_eq!(board.broadcasting, None);
    }
    driver.broadcast(0x1234).unwrap();
    assert_eq!(b.borrow().rab.broadcasting, Some(0x1234));

    // Bearings all around the robot and ranges across the arena come back at the board's
    // resolution (0.0001 rad, 0.1 cm), in the driver's (−π, π] convention.
    let mut sent = Vec::new();
    for k in 0..24 {
        let p = Packet {
            sender: 0,
            range_cm: 0.37 + 2.9 * k as f32,
            bearing: -PI + 0.0003 + k as f32 * (2.0 * PI / 24.0),
        };
        b.borrow_mut()
            .rab
            .inbox
            .push(Message::from_packet(100 + k, &p));
        sent.push((100 + k, p));
    }
    let mut got = heapless::Vec::new();
    driver.receive(&mut got).unwrap();
    // The driver reads at most 16 per call; the rest wait on the board.
    assert_eq!(got.len(), 16);
    assert_eq!(b.borrow().rab.inbox.len(), 8);
    driver.receive(&mut got).unwrap();
    assert_eq!(got.len(), 24);
    for (g, (data, p)) in got.iter().zip(&sent) {
        assert_eq!(g.sender, *data);
        let d = (g.bearing - p.bearing).rem_euclid(2.0 * PI);
        assert!(d.min(2.0 * PI - d) <= 0.00006, "{g:?} vs {p:?}");
        assert!(g.bearing > -PI && g.bearing <= PI);
        assert!((g.range_cm - p.range_cm).abs() <= 0.051, "{g:?} vs {p:?}");
    }
    // Nothing left: a further call reads only the "message available" register.
    let before = b.borrow().stats.transactions;
    let mut more = heapless::Vec::new();
    driver.receive(&mut more).unwrap();
    assert!(more.is_empty());
    assert_eq!(b.borrow().stats.transactions, before + 1);
}

#[test]
fn one_register_per_transaction() {
    let b = bus(true, BusFaults::NONE);
    let p = Packet {
        sender: 0,
        range_cm: 12.3,
        bearing: 1.5,
    };
    b.borrow_mut()
        .rab
        .inbox
        .push(Message::from_packet(0xBEEF, &p));
    let mut i2c = SimI2c(b.clone());
    let mut reg = |r: u8| {
        let mut v = [0u8];
        i2c.write_read(0x20, &[r], &mut v).unwrap();
        v[0]
    };
    assert_eq!(reg(0), 1);
    assert_eq!((reg(1), reg(2)), (0xBE, 0xEF));
    assert_eq!(u16::from_be_bytes([reg(3), reg(4)]), 15000);
    assert_eq!(u16::from_be_bytes([reg(5), reg(6)]), 123);
    assert_eq!(reg(9), 2, "1.5 rad is in the third 30° sector");
    assert_eq!(reg(0), 0, "queue now empty");
    // Addresses nobody answers.
    assert!(SimI2c(b).write(0x29, &[0]).is_err());
}

#[test]
fn infrared_samples_go_through_the_firmware_calibration() {
    let mut ir = SimInfrared::default();
    let proximity = [0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0, 0.333];
    let light = [1.0, 0.0, 0.5, 0.2, 0.7, 0.05, 0.99, 0.0];
    ir.load(&proximity, &light);
    let reading = ir.read().unwrap();
    for i in 0..8 {
        assert!((reading.proximity[i] - proximity[i]).abs() <= 1.0 / 6000.0 + 1e-6);
        assert!((reading.light[i] - light[i]).abs() <= 1.0 / 2000.0 + 1e-6);
    }
    // GCtronic order underneath: IR7 is the reference model's front-left sensor.
    let raw = ir.raw();
    assert_eq!(raw[7].0 - raw[7].1, 0);
    assert_eq!(raw[0].0 - raw[0].1, 999);
}

#[test]
fn wheels_are_clamped_to_the_robot_limit() {
    let mut w = SimWheels::default();
    w.set_speed(20.0, -30.0).unwrap();
    assert_eq!((w.left, w.right), (12.0, -12.0));
    w.set_speed(f32::NAN, 3.5).unwrap();
    assert_eq!((w.left, w.right), (0.0, 3.5));
}
