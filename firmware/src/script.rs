//! A deterministic scripted robot: raw sensor samples computed from the step number, so the host
//! tests and the emulator image drive the controller through the same several hundred steps and
//! produce byte-identical traces.
//!
//! Over a period of 240 steps the floor goes white, grey, black, grey, white; obstacles appear
//! ahead on the left and on the right (Exploration turns both ways) and behind; a light turns
//! around the robot and is dimmed below the reference model's threshold for a while (phototaxis
//! falls back to straight ahead); 0 to 5 neighbours are heard, with the robot's own packet, a
//! duplicate sender and an invalid zero-bearing packet mixed in. The samples are raw (ADC counts in
//! GCtronic's IR order, ground deltas 0..1000) and go through the same calibration and reordering
//! as the real drivers' output. A [`Scenario`] may also schedule device faults.

use core::f32::consts::PI;

use heapless::Vec;
use pfsm_shared::robot::{GROUND_SENSORS, PROXIMITY_SENSORS, SENSOR_ANGLES};
use pfsm_shared::trace::{Device, EncodeError, FaultKind, TraceWriter};
use pfsm_shared::Machine;

use crate::behaviour::WheelSpeeds;
use crate::controller::{Controller, Robot};
use crate::hal::{
    normalise, DeviceError, GroundSensor, InfraredCalibration, InfraredReading, Packet,
    ProximityArray, RabReceiver, TraceSink, Wheels, GCTRONIC_INDEX, MAX_PACKETS,
};
use crate::logger::{Entry, FrameEncoder, LogError, Logger, TraceQueue};

/// The scripted robot's id.
pub const SCRIPT_ROBOT: u16 = 1;
/// Steps after which the script repeats.
pub const PERIOD: u32 = 240;
/// Full-scale ground delta (ARGoS's default calibration range 0..1000).
pub const GROUND_FULL_SCALE: u16 = 1000;

/// A device that fails with `kind` at steps `from..until`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScriptedFault {
    pub device: Device,
    pub from: u32,
    pub until: u32,
    pub kind: FaultKind,
}

/// Which faults the scripted devices inject.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Scenario {
    pub faults: &'static [ScriptedFault],
}

impl Scenario {
    /// Every device always answers.
    pub const HEALTHY: Scenario = Scenario { faults: &[] };

    /// A bus drill: the ground module stops acknowledging for steps 50..60, the range-and-bearing
    /// board returns bad data for steps 120..125 and the bus errs on it at 200..201; each recovers.
    /// The emulator image runs it so that its log shows the controller's fault and recovery lines.
    pub const FAULT_DRILL: Scenario = Scenario {
        faults: &[
            ScriptedFault {
                device: Device::GroundSensor,
                from: 50,
                until: 60,
                kind: FaultKind::Nack,
            },
            ScriptedFault {
                device: Device::RangeAndBearing,
                from: 120,
                until: 125,
                kind: FaultKind::BadData,
            },
            ScriptedFault {
                device: Device::RangeAndBearing,
                from: 200,
                until: 201,
                kind: FaultKind::Bus,
            },
        ],
    };

    fn fault(&self, device: Device, step: u32) -> Result<(), ScriptedError> {
        match self
            .faults
            .iter()
            .find(|f| f.device == device && (f.from..f.until).contains(&step))
        {
            Some(f) => Err(ScriptedError(f.kind)),
            None => Ok(()),
        }
    }
}

/// The error a scripted device reports: the fault kind it was told to inject.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScriptedError(pub FaultKind);

impl DeviceError for ScriptedError {
    fn fault_kind(&self) -> FaultKind {
        self.0
    }
}

/// A small integer hash of (step, channel), for sensor noise.
fn noise(step: u32, channel: u32, amplitude: u32) -> u32 {
    let mut x = step
        .wrapping_mul(0x9E37_79B9)
        .wrapping_add(channel.wrapping_mul(0x85EB_CA6B));
    x ^= x >> 15;
    x = x.wrapping_mul(0x2C1B_3C6D);
    x ^= x >> 12;
    x % (amplitude + 1)
}

/// Raw infrared samples at `step`, GCtronic order: (ambient, reflected) per sensor.
pub fn infrared_samples(step: u32) -> [(u16, u16); PROXIMITY_SENSORS] {
    let t = step % PERIOD;
    // Light: turns once every 160 steps; dimmed at t in 150..190.
    let light_direction = 2.0 * PI * (step % 160) as f32 / 160.0;
    let intensity = if (150..190).contains(&t) { 0.1 } else { 0.9 };
    // Obstacle deltas in reference-model order (index = angle index).
    let mut delta = [0u16; PROXIMITY_SENSORS];
    match t % 45 {
        10..=15 => {
            // Front left (≈ 17°, 50°).
            delta[0] = 1500;
            delta[1] = 700;
        }
        30..=33 => {
            // Front right (≈ 343°, 310°).
            delta[7] = 1800;
            delta[6] = 900;
        }
        _ => {}
    }
    if (60..65).contains(&t) {
        // Behind (≈ 150°, 210°): no avoidance, but phototaxis is pushed forward.
        delta[3] = 1200;
        delta[4] = 1200;
    }
    let mut samples = [(0u16, 0u16); PROXIMITY_SENSORS];
    for (g, sample) in samples.iter_mut().enumerate() {
        // Reference-model index of GCtronic sensor g.
        let i = GCTRONIC_INDEX.iter().position(|&x| x == g).unwrap_or(0);
        let facing = libm::cosf(SENSOR_ANGLES[i] - light_direction).max(0.0);
        let light = intensity * facing;
        let ambient =
            ((4000.0 - 4000.0 * light) as u16).saturating_sub(noise(step, g as u32, 30) as u16);
        let d = delta[i] + noise(step, 8 + g as u32, 25) as u16;
        *sample = (ambient, ambient.saturating_sub(d));
    }
    samples
}

/// Raw ground deltas at `step` (left, centre, right), 0..1000, larger = whiter.
pub fn ground_samples(step: u32) -> [u16; GROUND_SENSORS] {
    let base = match step % PERIOD {
        0..=59 => 940,
        60..=99 => 500,
        100..=159 => 5,
        160..=199 => 480,
        _ => 930,
    };
    let mut out = [0u16; GROUND_SENSORS];
    for (c, o) in out.iter_mut().enumerate() {
        *o = (base + noise(step, 20 + c as u32, 20) as u16).min(GROUND_FULL_SCALE);
    }
    out
}

/// Packets heard at `step`.
pub fn packets(step: u32) -> Vec<Packet, MAX_PACKETS> {
    const NEIGHBOURS: [u16; 8] = [0, 1, 3, 5, 2, 0, 4, 1];
    let n = NEIGHBOURS[((step / 30) % NEIGHBOURS.len() as u32) as usize];
    let mut out = Vec::new();
    for j in 0..n {
        let bearing = wrap(0.7 * j as f32 + 0.05 * (step % 400) as f32);
        let _ = out.push(Packet {
            sender: 10 + j,
            range_cm: 8.0 + 9.0 * j as f32 + (step % 7) as f32,
            bearing,
        });
    }
    if step % 13 == 0 {
        // The robot hears itself: ignored.
        let _ = out.push(Packet {
            sender: SCRIPT_ROBOT,
            range_cm: 0.0,
            bearing: 1.0,
        });
    }
    if n > 0 && step % 17 == 0 {
        // A second packet of the same sender replaces the first.
        let _ = out.push(Packet {
            sender: 10,
            range_cm: 30.0,
            bearing: -2.0,
        });
    }
    if step % 50 == 0 {
        // Zero bearing: invalid for a sender not yet heard this step.
        let _ = out.push(Packet {
            sender: 99,
            range_cm: 12.0,
            bearing: 0.0,
        });
    }
    out
}

/// An angle brought into (−π, π].
fn wrap(angle: f32) -> f32 {
    let a = angle % (2.0 * PI);
    if a > PI {
        a - 2.0 * PI
    } else if a <= -PI {
        a + 2.0 * PI
    } else {
        a
    }
}

/// Each scripted device counts its own calls; the controller calls each once per step.
#[derive(Clone, Copy, Debug)]
struct Clock {
    step: u32,
    scenario: Scenario,
}

impl Clock {
    fn tick(&mut self, device: Device) -> (u32, Result<(), ScriptedError>) {
        let step = self.step;
        self.step = self.step.wrapping_add(1);
        (step, self.scenario.fault(device, step))
    }
}

/// The scripted infrared array: raw samples calibrated with [`InfraredCalibration::DEFAULT`].
#[derive(Clone, Copy, Debug)]
pub struct ScriptedInfrared(Clock);

impl ProximityArray for ScriptedInfrared {
    type Error = ScriptedError;

    fn read(&mut self) -> Result<InfraredReading, ScriptedError> {
        let (step, fault) = self.0.tick(Device::Proximity);
        fault?;
        Ok(InfraredCalibration::DEFAULT.reading(&infrared_samples(step)))
    }
}

/// The scripted ground module.
#[derive(Clone, Copy, Debug)]
pub struct ScriptedGround(Clock);

impl GroundSensor for ScriptedGround {
    type Error = ScriptedError;

    fn read(&mut self) -> Result<[f32; GROUND_SENSORS], ScriptedError> {
        let (step, fault) = self.0.tick(Device::GroundSensor);
        fault?;
        Ok(ground_samples(step).map(|d| normalise(d as f32, 0.0, GROUND_FULL_SCALE as f32)))
    }
}

/// The scripted range-and-bearing board; remembers the id it was asked to broadcast.
#[derive(Clone, Copy, Debug)]
pub struct ScriptedRab {
    clock: Clock,
    pub broadcasting: Option<u16>,
}

impl RabReceiver for ScriptedRab {
    type Error = ScriptedError;

    fn receive(&mut self, out: &mut Vec<Packet, MAX_PACKETS>) -> Result<(), ScriptedError> {
        let (step, fault) = self.clock.tick(Device::RangeAndBearing);
        fault?;
        for p in packets(step) {
            if out.push(p).is_err() {
                break;
            }
        }
        Ok(())
    }

    fn broadcast(&mut self, id: u16) -> Result<(), ScriptedError> {
        self.broadcasting = Some(id);
        Ok(())
    }
}

/// The scripted wheels: remember the last speeds they were given.
#[derive(Clone, Copy, Debug)]
pub struct ScriptedWheels {
    clock: Clock,
    pub speeds: WheelSpeeds,
}

impl Wheels for ScriptedWheels {
    type Error = ScriptedError;

    fn set_speed(&mut self, left_cm_s: f32, right_cm_s: f32) -> Result<(), ScriptedError> {
        let (_, fault) = self.clock.tick(Device::Wheels);
        fault?;
        self.speeds = WheelSpeeds {
            left: left_cm_s,
            right: right_cm_s,
        };
        Ok(())
    }

    fn stop(&mut self) -> Result<(), ScriptedError> {
        // A stop after a failed set_speed belongs to the same step: no tick.
        self.speeds = WheelSpeeds::STOP;
        Ok(())
    }
}

/// The scripted robot's devices.
pub type ScriptedRobot = Robot<ScriptedInfrared, ScriptedGround, ScriptedRab, ScriptedWheels>;

/// A scripted robot at step 0 of `scenario`.
pub fn robot(scenario: Scenario) -> ScriptedRobot {
    let clock = Clock { step: 0, scenario };
    Robot {
        infrared: ScriptedInfrared(clock),
        ground: ScriptedGround(clock),
        rab: ScriptedRab {
            clock,
            broadcasting: None,
        },
        wheels: ScriptedWheels {
            clock,
            speeds: WheelSpeeds::STOP,
        },
    }
}

/// Bytes of trace queue [`run_script`] uses.
pub const SCRIPT_QUEUE_BYTES: usize = 2048;

/// What a scripted run did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScriptReport {
    pub steps: u32,
    /// Entries the sink accepted (the bytes of one logged record: its frame, after a flushed steps
    /// frame if one was pending).
    pub entries: u32,
    /// Frames lost to a full queue.
    pub dropped: u32,
    /// Records that could not be encoded.
    pub encode_errors: u32,
    /// State of the machine after the last step.
    pub final_state: u8,
}

fn count<E>(result: Result<(), LogError<E>>, report: &mut ScriptReport) {
    if let Err(LogError::Encode(_)) = result {
        report.encode_errors += 1;
    }
}

/// Runs `machine` on the scripted robot (id [`SCRIPT_ROBOT`], run 0) for `steps` steps with
/// generator seed `seed`, writing the trace in the frame format of `pfsm_shared::trace` to `sink`:
/// the bytes the emulator image and a host run both produce.
pub fn run_script<S: TraceSink + ?Sized>(
    machine: Machine,
    seed: u64,
    steps: u32,
    scenario: Scenario,
    sink: &mut S,
) -> Result<ScriptReport, EncodeError> {
    let writer = TraceWriter::new(SCRIPT_ROBOT)?;
    Ok(run_script_with(
        machine, seed, steps, scenario, writer, sink,
    ))
}

/// [`run_script`] with any encoder: header, one step's records after another, end; the queue is
/// drained into `sink` after every step, so with a sink that accepts everything nothing is dropped.
pub fn run_script_with<E: FrameEncoder, S: TraceSink + ?Sized>(
    machine: Machine,
    seed: u64,
    steps: u32,
    scenario: Scenario,
    encoder: E,
    sink: &mut S,
) -> ScriptReport {
    let queue: TraceQueue<SCRIPT_QUEUE_BYTES> = TraceQueue::new();
    let mut logger = Logger::new(&queue, encoder);
    let mut robot = robot(scenario);
    let mut controller = Controller::new(machine, SCRIPT_ROBOT, seed);
    let mut report = ScriptReport {
        steps,
        entries: 0,
        dropped: 0,
        encode_errors: 0,
        final_state: 0,
    };
    let header = controller.header(0);
    count(logger.log(0, Entry::Header(&header)), &mut report);
    report.entries += queue.transmit(sink) as u32;
    for _ in 0..steps {
        let outcome = controller.step(&mut robot, &mut logger);
        count(outcome.log_error.map_or(Ok(()), Err), &mut report);
        report.entries += queue.transmit(sink) as u32;
    }
    let end = controller.end();
    count(logger.log(steps, Entry::End(&end)), &mut report);
    report.entries += queue.transmit(sink) as u32;
    report.dropped = logger.dropped_total();
    report.final_state = controller.executor().state();
    report
}
