//! One robot's control loop body: sensors → reference model → machine step → wheels → trace.
//!
//! Faults: a device error never panics. On a step where any device fails, the wheels are stopped
//! instead of following the behaviour, and a [`Fault`] record is written when a device starts
//! failing (or fails differently); a `Recovered` fault record is written on the first step it
//! answers again. The machine itself keeps stepping on such a step, on the last good readings of
//! the failed device (the reference model keeps what it last saw): the behaviour runs, conditions
//! are evaluated and random draws are taken exactly as on any other step, and the step is logged
//! with the observation it used. So the trace has one Step record per control step and every
//! decision in it was really sampled from the logged observation, which is all the estimator needs;
//! the Fault records tell when the robot stood still.

use heapless::Vec;
use pfsm_shared::robot::CONTROL_PERIOD_MS;
use pfsm_shared::trace::{Device, End, Fault, FaultKind, Header, Step, FORMAT_VERSION};
use pfsm_shared::Machine;

use crate::behaviour::WheelSpeeds;
use crate::executor::Executor;
use crate::hal::{
    DeviceError, GroundSensor, Packet, ProximityArray, RabReceiver, Wheels, MAX_PACKETS,
};
use crate::logger::{Entry, FrameEncoder, LogError, Logger};
use crate::random::RobotRng;
use crate::reference_model::{Readings, ReferenceModel};

/// The devices one controller drives.
pub struct Robot<P, G, R, W> {
    pub infrared: P,
    pub ground: G,
    pub rab: R,
    pub wheels: W,
}

/// The devices in the order of [`Controller`]'s fault table.
const DEVICES: [Device; 4] = [
    Device::Proximity,
    Device::GroundSensor,
    Device::RangeAndBearing,
    Device::Wheels,
];

/// The names the log gives the devices of [`DEVICES`].
const DEVICE_NAMES: [&str; 4] = ["proximity", "ground sensor", "range-and-bearing", "wheels"];

/// The log's name for a fault kind.
fn fault_name(kind: FaultKind) -> &'static str {
    match kind {
        FaultKind::Nack => "no acknowledge",
        FaultKind::Bus => "bus error",
        FaultKind::BadData => "bad data",
        FaultKind::Absent => "absent",
        FaultKind::Recovered => "recovered",
        FaultKind::Unknown(_) => "unknown fault",
    }
}

/// What one control step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutcome<E> {
    /// The step as logged.
    pub step: Step,
    /// The wheel speeds commanded (zero on a faulted step).
    pub wheels: WheelSpeeds,
    /// True if some device failed this step.
    pub faulted: bool,
    /// The first record of this step that did not reach the queue, if any.
    pub log_error: Option<LogError<E>>,
}

/// The controller of one robot: its machine, reference model, generator and fault state.
#[derive(Clone, Debug)]
pub struct Controller {
    robot: u16,
    seed: u64,
    executor: Executor,
    model: ReferenceModel,
    rng: RobotRng,
    steps: u32,
    /// Current fault of each device of [`DEVICES`], `None` while it answers.
    faults: [Option<FaultKind>; 4],
    packets: Vec<Packet, MAX_PACKETS>,
}

impl Controller {
    /// A controller for robot `robot` running `machine` with its generator seeded by `seed`.
    pub fn new(machine: Machine, robot: u16, seed: u64) -> Controller {
        Controller {
            robot,
            seed,
            executor: Executor::new(machine),
            model: ReferenceModel::new(robot),
            rng: RobotRng::new(seed),
            steps: 0,
            faults: [None; 4],
            packets: Vec::new(),
        }
    }

    /// The trace header for run `run`, to be logged before the first step.
    pub fn header(&self, run: u32) -> Header {
        Header {
            version: FORMAT_VERSION,
            robot: self.robot,
            run,
            seed: self.seed,
            machine: self.executor.machine().clone(),
            control_period_ms: CONTROL_PERIOD_MS,
        }
    }

    /// The trace's closing record.
    pub fn end(&self) -> End {
        End { steps: self.steps }
    }

    /// Control steps done so far.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    pub fn executor(&self) -> &Executor {
        &self.executor
    }

    pub fn model(&self) -> &ReferenceModel {
        &self.model
    }

    /// Runs one control step on `robot`, logging its records into `logger`.
    pub fn step<P, G, R, W, E, const BYTES: usize>(
        &mut self,
        robot: &mut Robot<P, G, R, W>,
        logger: &mut Logger<'_, E, BYTES>,
    ) -> StepOutcome<E::Error>
    where
        P: ProximityArray,
        G: GroundSensor,
        R: RabReceiver,
        W: Wheels,
        E: FrameEncoder,
    {
        let step = self.steps;
        let mut log_error = None;

        let infrared = robot.infrared.read();
        let ground = robot.ground.read();
        self.packets.clear();
        let received = robot.rab.receive(&mut self.packets);
        let broadcast = robot.rab.broadcast(self.robot);

        let mut faulted = false;
        let results = [
            infrared.as_ref().err().map(DeviceError::fault_kind),
            ground.as_ref().err().map(DeviceError::fault_kind),
            received
                .as_ref()
                .err()
                .or(broadcast.as_ref().err())
                .map(DeviceError::fault_kind),
        ];
        for (device, result) in results.into_iter().enumerate() {
            faulted |= result.is_some();
            self.note(device, result, step, logger, &mut log_error);
        }

        self.model.update(Readings {
            infrared: infrared.as_ref().ok(),
            ground: ground.ok(),
            packets: received.is_ok().then_some(self.packets.as_slice()),
        });

        let (behaviour_wheels, record) = self.executor.step(&self.model, &mut self.rng);
        let wheels = if faulted {
            WheelSpeeds::STOP
        } else {
            behaviour_wheels
        };
        keep_first(&mut log_error, logger.log(step, Entry::Step(&record)).err());

        let applied = robot.wheels.set_speed(wheels.left, wheels.right);
        if applied.is_err() {
            // Try to leave the robot standing; if the wheels do not answer this fails too.
            let _ = robot.wheels.stop();
        }
        let wheel_fault = applied.as_ref().err().map(DeviceError::fault_kind);
        faulted |= wheel_fault.is_some();
        self.note(3, wheel_fault, step, logger, &mut log_error);

        self.steps = self.steps.wrapping_add(1);
        StepOutcome {
            step: record,
            wheels: if wheel_fault.is_some() {
                WheelSpeeds::STOP
            } else {
                wheels
            },
            faulted,
            log_error,
        }
    }

    /// Updates device `index`'s fault state from this step's result and logs any change.
    ///
    /// Inline, as nothing changes on almost every step; the change itself is [`Controller::change`].
    #[inline]
    fn note<E: FrameEncoder, const BYTES: usize>(
        &mut self,
        index: usize,
        result: Option<FaultKind>,
        step: u32,
        logger: &mut Logger<'_, E, BYTES>,
        log_error: &mut Option<LogError<E::Error>>,
    ) {
        // Still answering, or still failing the same way: nothing to log.
        if self.faults[index] == result {
            return;
        }
        self.change(index, result, step, logger, log_error);
    }

    /// Device `index` started failing, fails differently, or recovered (`result` differs from its
    /// fault state): logs the fault record.
    #[cold]
    fn change<E: FrameEncoder, const BYTES: usize>(
        &mut self,
        index: usize,
        result: Option<FaultKind>,
        step: u32,
        logger: &mut Logger<'_, E, BYTES>,
        log_error: &mut Option<LogError<E::Error>>,
    ) {
        let kind = match result {
            None => {
                info!("{=str} recovered at step {=u32}", DEVICE_NAMES[index], step);
                FaultKind::Recovered
            }
            Some(new) => {
                warn!(
                    "{=str} fault at step {=u32}: {=str}",
                    DEVICE_NAMES[index],
                    step,
                    fault_name(new)
                );
                new
            }
        };
        self.faults[index] = result;
        let fault = Fault {
            step,
            device: DEVICES[index],
            kind,
        };
        keep_first(log_error, logger.log(step, Entry::Fault(&fault)).err());
    }
}

fn keep_first<E>(slot: &mut Option<E>, error: Option<E>) {
    if slot.is_none() {
        *slot = error;
    }
}
