//! A swarm run: the world, and on every robot the firmware's controller, reference model, executor
//! and trace logger, stepped together at 10 Hz.
//!
//! Each step: every robot senses at the current poses; the readings are latched into its
//! simulated devices; robot by robot (id order) the controller steps (drivers → reference model →
//! machine → wheels → trace) and its trace queue is drained into the robot's frame buffer; the ids
//! the robots' boards broadcast are updated (they are heard from the next step on, as in ARGoS);
//! the world moves. After the last step each robot logs its End record.
//!
//! Seeds (all from the run seed `s`, with SplitMix64's finaliser `mix`):
//! - the world (placement and sensor/wheel noise) is seeded with `s`;
//! - robot `r`'s controller generator with [`robot_seed`]`(s, r) = mix(s ^ mix(0x5EED_0000 + r))`;
//! - robot `r`'s bus fault stream with [`fault_seed`]`(s, r) = mix(s ^ mix(0xFA17_0000 + r))`.

use core::cell::{Cell, RefCell};
use core::fmt;
use std::rc::Rc;

use pfsm_firmware::drivers::ground::{Calibration, GroundModule};
use pfsm_firmware::drivers::rab::{RangeAndBearing, RangeCalibration};
use pfsm_firmware::hal::{GroundSensor, RabReceiver, TraceSink};
use pfsm_firmware::logger::{Entry, FrameEncoder, LogError, Logger, TraceQueue};
use pfsm_firmware::{Controller, Robot};
use pfsm_shared::robot::GROUND_SENSORS;
use pfsm_shared::trace::{
    encode_mission, encode_run, EncodeError, MissionRecord, RunRecord, TraceWriter, MAX_FRAME,
};
use pfsm_shared::{Behaviour, Condition, Machine};

use crate::devices::{
    Bus, BusFaults, BusStats, DirectGround, DirectRab, Message, SimI2c, SimInfrared, SimWheels,
};
use crate::mission::Mission;
use crate::sensors::SensorReadings;
use crate::world::{Senses, SimError, World};

/// How the controller reaches the simulated hardware.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Mode {
    /// The firmware's ground-sensor and range-and-bearing drivers over a simulated I²C bus
    /// (fault injection possible).
    #[default]
    Firmware,
    /// The boards' values handed over without bus and drivers (see [`crate::devices::direct`]).
    Direct,
}

/// Faults to inject (firmware-in-the-loop mode only).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Faults {
    /// Per-robot bus fault chances.
    pub bus: BusFaults,
    /// Robots without a ground module.
    pub absent_ground: Vec<u16>,
}

impl Faults {
    pub fn is_none(&self) -> bool {
        self.bus.is_none() && self.absent_ground.is_empty()
    }
}

/// Everything about a run but the machine and the seed.
#[derive(Clone, Debug, PartialEq)]
pub struct RunConfig {
    pub mission: Mission,
    pub mode: Mode,
    pub faults: Faults,
}

impl RunConfig {
    /// The mission, firmware in the loop, no faults.
    pub fn new(mission: Mission) -> RunConfig {
        RunConfig {
            mission,
            mode: Mode::Firmware,
            faults: Faults::default(),
        }
    }
}

/// Why a run could not be done.
#[derive(Clone, Debug, PartialEq)]
pub enum RunError {
    Sim(SimError),
    /// A fault chance is not a probability.
    BadFaultChance(&'static str),
    /// `absent_ground` names a robot the mission does not have.
    NoSuchRobot {
        robot: u16,
        robots: usize,
    },
    /// Faults are injected on the bus, which the direct mode does not have.
    FaultsNeedFirmwareMode,
    /// A recording to replay has another number of robots than the mission.
    RecordingMismatch {
        robots: usize,
        recorded: usize,
    },
    /// A record could not be encoded (a machine the trace format cannot carry).
    Encode {
        robot: u16,
        error: EncodeError,
    },
}

impl fmt::Display for RunError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RunError::Sim(e) => write!(f, "{e}"),
            RunError::BadFaultChance(name) => write!(f, "{name} must be in [0, 1]"),
            RunError::NoSuchRobot { robot, robots } => write!(
                f,
                "robot {robot} cannot lack a ground module: the swarm has robots 0..{robots}"
            ),
            RunError::FaultsNeedFirmwareMode => write!(
                f,
                "fault injection needs the firmware-in-the-loop mode (faults happen on the bus)"
            ),
            RunError::RecordingMismatch { robots, recorded } => write!(
                f,
                "the recording holds {recorded} robots' readings per step, the mission has {robots}"
            ),
            RunError::Encode { robot, error } => {
                write!(
                    f,
                    "robot {robot}: a trace record could not be encoded: {error}"
                )
            }
        }
    }
}

impl std::error::Error for RunError {}

impl From<SimError> for RunError {
    fn from(e: SimError) -> Self {
        RunError::Sim(e)
    }
}

/// What one robot's devices and logger did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RobotReport {
    /// Steps on which some device failed (the wheels were stopped).
    pub faulted_steps: u32,
    /// Frames lost to a full trace queue (reported in the trace by Overflow records).
    pub dropped_frames: u32,
    /// The robot's bus (zero in direct mode).
    pub bus: BusStats,
    /// What the robot earned of the score (the world's own count, not read from the trace):
    /// foraging's objects delivered, aggregation's steps on the target.
    pub deliveries: u32,
}

/// The result of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunOutcome {
    /// Run number, score, robots, steps.
    pub record: RunRecord,
    /// The mission and settings the run was simulated with.
    pub mission: MissionRecord,
    /// Per robot (id order), the trace frames it sent: header, steps, faults, overflows, end.
    pub traces: Vec<Vec<u8>>,
    pub robots: Vec<RobotReport>,
}

impl RunOutcome {
    pub fn score(&self) -> f64 {
        self.record.score
    }

    /// The run as one dump in the trace frame format: every robot's frames (robot 0 first), then
    /// the run record frame and the mission record frame.
    pub fn dump(&self) -> Vec<u8> {
        let mut out: Vec<u8> =
            Vec::with_capacity(self.traces.iter().map(Vec::len).sum::<usize>() + 64);
        for t in &self.traces {
            out.extend_from_slice(t);
        }
        let mut frame = [0u8; MAX_FRAME];
        // A run record is a few bytes: always fits.
        if let Ok(n) = encode_run(&self.record, 0, &mut frame) {
            out.extend_from_slice(&frame[..n]);
        }
        if let Ok(n) = encode_mission(&self.mission, 1, &mut frame) {
            out.extend_from_slice(&frame[..n]);
        }
        out
    }
}

pub use crate::rng::mix;

/// Seed of robot `robot`'s controller generator in the run seeded `seed`.
pub fn robot_seed(seed: u64, robot: u16) -> u64 {
    mix(seed ^ mix(0x5EED_0000 + robot as u64))
}

/// Seed of robot `robot`'s bus fault stream in the run seeded `seed`.
pub fn fault_seed(seed: u64, robot: u16) -> u64 {
    mix(seed ^ mix(0xFA17_0000 + robot as u64))
}

/// The firmware's trace encoder ([`TraceWriter`]) with a flag set whenever a record produced
/// bytes, so the run drains a robot's queue only when it holds something.
pub struct TraceEncoder {
    pub writer: TraceWriter,
    pub wrote: Rc<Cell<bool>>,
    /// False when only the score is wanted ([`run_score`]): step records are not encoded (the
    /// header, faults and end still are, so a machine the format cannot carry is refused alike).
    pub steps: bool,
}

impl FrameEncoder for TraceEncoder {
    type Error = EncodeError;

    fn encode(&mut self, record: Entry<'_>, out: &mut [u8]) -> Result<usize, EncodeError> {
        if !self.steps && matches!(record, Entry::Step(_)) {
            return Ok(0);
        }
        let n = self.writer.encode(record, out)?;
        if n > 0 {
            self.wrote.set(true);
        }
        Ok(n)
    }

    fn frames_in(&self, bytes: &[u8]) -> u32 {
        self.writer.frames_in(bytes)
    }
}

/// A robot's frames as its trace link delivers them.
#[derive(Clone, Debug, Default)]
pub struct FrameBuffer(pub Vec<u8>);

impl TraceSink for FrameBuffer {
    fn send(&mut self, frame: &[u8]) -> bool {
        self.0.extend_from_slice(frame);
        true
    }
}

/// Bytes of each robot's trace queue (drained after every control step).
pub const QUEUE_BYTES: usize = 4096;

/// What the run loop needs of a robot's boards beyond the controller's traits.
trait Boards {
    type Ground: GroundSensor;
    type Rab: RabReceiver;
    fn load_ground(&mut self, ground: &mut Self::Ground, readings: [f32; GROUND_SENSORS]);
    fn deliver(&mut self, rab: &mut Self::Rab, message: Message);
    fn broadcasting(&self, rab: &Self::Rab) -> Option<u16>;
    fn stats(&self) -> BusStats;
}

/// Firmware in the loop: the boards sit on the robot's bus, the drivers own handles on it.
struct OnBus(Rc<RefCell<Bus>>);

impl Boards for OnBus {
    type Ground = GroundModule<SimI2c>;
    type Rab = RangeAndBearing<SimI2c>;

    fn load_ground(&mut self, _: &mut Self::Ground, readings: [f32; GROUND_SENSORS]) {
        if let Some(g) = self.0.borrow_mut().ground.as_mut() {
            g.load(readings);
        }
    }

    fn deliver(&mut self, _: &mut Self::Rab, message: Message) {
        self.0.borrow_mut().rab.inbox.push(message);
    }

    fn broadcasting(&self, _: &Self::Rab) -> Option<u16> {
        self.0.borrow().rab.broadcasting
    }

    fn stats(&self) -> BusStats {
        self.0.borrow().stats
    }
}

/// Direct: the devices are the boards.
struct Direct;

impl Boards for Direct {
    type Ground = DirectGround;
    type Rab = DirectRab;

    fn load_ground(&mut self, ground: &mut DirectGround, readings: [f32; GROUND_SENSORS]) {
        ground.load(readings);
    }

    fn deliver(&mut self, rab: &mut DirectRab, message: Message) {
        rab.inbox.push(message);
    }

    fn broadcasting(&self, rab: &DirectRab) -> Option<u16> {
        rab.broadcasting
    }

    fn stats(&self) -> BusStats {
        BusStats::default()
    }
}

type SimRobot<B> = Robot<SimInfrared, <B as Boards>::Ground, <B as Boards>::Rab, SimWheels>;

/// Runs `machine` on every robot of `config.mission` as run number `run` seeded `seed`.
pub fn run(
    machine: &Machine,
    config: &RunConfig,
    run: u32,
    seed: u64,
) -> Result<RunOutcome, RunError> {
    validate(config)?;
    let world = World::new(config.mission.clone(), seed)?;
    with_devices(machine, config, (run, seed, Traces::Kept), world)
}

/// The score of [`run`]`(machine, config, run, seed)` alone: the same run, without encoding the
/// robots' step records nobody will read (a design's evaluations without dumps, fresh runs that
/// only count) and, when no faults are injected, without simulating the sensors the machine
/// never reads ([`senses_read_by`]). The score is the same bit for bit.
pub fn run_score(
    machine: &Machine,
    config: &RunConfig,
    run: u32,
    seed: u64,
) -> Result<f64, RunError> {
    validate(config)?;
    let mut world = World::new(config.mission.clone(), seed)?;
    // With faults, fewer messages would mean fewer bus transactions, each of which may fail.
    if config.faults.is_none() {
        world.sense_only(senses_read_by(machine));
    }
    with_devices(machine, config, (run, seed, Traces::ScoreOnly), world).map(|o| o.score())
}

/// The sensors the reachable states of `machine` read to move and to leave their states: light
/// for phototaxis and anti-phototaxis; packets for attraction, repulsion and the neighbour-count
/// conditions; the ground for the floor conditions. (The trace logs every observation, so a run
/// that keeps its trace senses everything.)
pub fn senses_read_by(machine: &Machine) -> Senses {
    let reachable = machine.reachable();
    let mut senses = Senses {
        light: false,
        ground: false,
        packets: false,
    };
    for (s, state) in machine.states().iter().enumerate() {
        if !reachable[s] {
            continue;
        }
        match state.behaviour {
            Behaviour::Phototaxis | Behaviour::AntiPhototaxis => senses.light = true,
            Behaviour::Attraction { .. } | Behaviour::Repulsion { .. } => senses.packets = true,
            Behaviour::Exploration { .. } | Behaviour::Stop => {}
        }
        for t in &state.transitions {
            match t.condition {
                Condition::BlackFloor { .. }
                | Condition::GrayFloor { .. }
                | Condition::WhiteFloor { .. } => senses.ground = true,
                Condition::NeighborsCount { .. } | Condition::InvertedNeighborsCount { .. } => {
                    senses.packets = true
                }
                Condition::FixedProbability { .. } => {}
            }
        }
    }
    senses
}

/// Whether a run's traces are wanted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Traces {
    Kept,
    ScoreOnly,
}

/// Every robot's sensor readings at every step of a run: what the world showed the controllers.
/// Replayed ([`replay`]), it drives the same controllers to the same traces without the world.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// Per step, every robot's readings in id order.
    pub steps: Vec<Vec<SensorReadings>>,
    /// The run's score.
    pub score: f64,
    /// Objects each robot delivered.
    pub deliveries: Vec<u32>,
}

/// [`run`], also recording every robot's readings at every step.
pub fn record(
    machine: &Machine,
    config: &RunConfig,
    run: u32,
    seed: u64,
) -> Result<(RunOutcome, Recording), RunError> {
    validate(config)?;
    let world = World::new(config.mission.clone(), seed)?;
    let mut recorder = Recorder {
        world,
        recording: Recording::default(),
    };
    let outcome = with_devices(machine, config, (run, seed, Traces::Kept), &mut recorder)?;
    recorder.recording.score = outcome.record.score;
    recorder.recording.deliveries = outcome.robots.iter().map(|r| r.deliveries).collect();
    Ok((outcome, recorder.recording))
}

/// Runs the controllers of run `run` seeded `seed` on a recording of what they sensed, without
/// the world: with the machine, configuration and seed of the recorded run it gives the same
/// traces, as the controllers and their devices are deterministic. (The wheels move nothing, so
/// a different machine would not see what it would have made the world show it.) It runs as many
/// steps as the recording holds, whatever the mission's length; the outcome's score is the
/// recorded one.
///
/// The firmware's share of a run's cost is measured this way (`cargo bench -p sim-hal --bench
/// swarm`).
pub fn replay(
    machine: &Machine,
    config: &RunConfig,
    run: u32,
    seed: u64,
    recording: &Recording,
) -> Result<RunOutcome, RunError> {
    validate(config)?;
    config.mission.validate().map_err(SimError::from)?;
    let robots = config.mission.robots;
    if let Some(readings) = recording.steps.iter().find(|r| r.len() != robots) {
        return Err(RunError::RecordingMismatch {
            robots,
            recorded: readings.len(),
        });
    }
    let playback = Playback {
        recording,
        robots,
        next: 0,
    };
    with_devices(machine, config, (run, seed, Traces::Kept), playback)
}

/// Checks the faults against the mission and the mode.
fn validate(config: &RunConfig) -> Result<(), RunError> {
    let robots = config.mission.robots;
    config
        .faults
        .bus
        .validate()
        .map_err(RunError::BadFaultChance)?;
    if let Some(&robot) = config
        .faults
        .absent_ground
        .iter()
        .find(|&&r| r as usize >= robots)
    {
        return Err(RunError::NoSuchRobot { robot, robots });
    }
    if config.mode == Mode::Direct && !config.faults.is_none() {
        return Err(RunError::FaultsNeedFirmwareMode);
    }
    Ok(())
}

/// What the controllers run against: the world, or a recording of what it showed them.
trait Surroundings {
    fn robots(&self) -> usize;
    fn steps(&self) -> u32;
    /// Every robot's readings for this step.
    fn sense(&mut self, out: &mut Vec<SensorReadings>);
    fn set_wheels(&mut self, robot: usize, left: f32, right: f32) -> Result<(), SimError>;
    /// Ends the step.
    fn step(&mut self);
    fn score(&self) -> f64;
    /// What robot `robot` earned of the score.
    fn deliveries(&self, robot: usize) -> u32;
}

impl Surroundings for World {
    fn robots(&self) -> usize {
        World::robots(self)
    }
    fn steps(&self) -> u32 {
        self.mission().steps
    }
    #[inline]
    fn sense(&mut self, out: &mut Vec<SensorReadings>) {
        self.sense_all(out);
    }
    #[inline]
    fn set_wheels(&mut self, robot: usize, left: f32, right: f32) -> Result<(), SimError> {
        World::set_wheels(self, robot, left, right)
    }
    #[inline]
    fn step(&mut self) {
        World::step(self);
    }
    fn score(&self) -> f64 {
        World::score(self)
    }
    fn deliveries(&self, robot: usize) -> u32 {
        World::deliveries(self).get(robot).copied().unwrap_or(0)
    }
}

/// The world, with each step's readings kept.
struct Recorder {
    world: World,
    recording: Recording,
}

impl Surroundings for &mut Recorder {
    fn robots(&self) -> usize {
        self.world.robots()
    }
    fn steps(&self) -> u32 {
        self.world.mission().steps
    }
    fn sense(&mut self, out: &mut Vec<SensorReadings>) {
        self.world.sense_all(out);
        self.recording.steps.push(out.clone());
    }
    fn set_wheels(&mut self, robot: usize, left: f32, right: f32) -> Result<(), SimError> {
        self.world.set_wheels(robot, left, right)
    }
    fn step(&mut self) {
        self.world.step();
    }
    fn score(&self) -> f64 {
        self.world.score()
    }
    fn deliveries(&self, robot: usize) -> u32 {
        self.world.deliveries().get(robot).copied().unwrap_or(0)
    }
}

/// A recording played back; wheel commands go nowhere.
struct Playback<'a> {
    recording: &'a Recording,
    robots: usize,
    next: usize,
}

impl Surroundings for Playback<'_> {
    fn robots(&self) -> usize {
        self.robots
    }
    fn steps(&self) -> u32 {
        self.recording.steps.len() as u32
    }
    fn sense(&mut self, out: &mut Vec<SensorReadings>) {
        out.clone_from(&self.recording.steps[self.next]);
    }
    fn set_wheels(&mut self, _: usize, _: f32, _: f32) -> Result<(), SimError> {
        Ok(())
    }
    fn step(&mut self) {
        self.next += 1;
    }
    fn score(&self) -> f64 {
        self.recording.score
    }
    fn deliveries(&self, robot: usize) -> u32 {
        self.recording.deliveries.get(robot).copied().unwrap_or(0)
    }
}

/// Fits every robot with its devices for `config.mode` and runs the controllers against
/// `surroundings`.
fn with_devices<S: Surroundings>(
    machine: &Machine,
    config: &RunConfig,
    (run, seed, traces): (u32, u64, Traces),
    surroundings: S,
) -> Result<RunOutcome, RunError> {
    let robots = surroundings.robots();
    let at = (run, seed, config.mission.record(), traces);
    match config.mode {
        Mode::Firmware => {
            let mut boards = Vec::with_capacity(robots);
            let mut devices = Vec::with_capacity(robots);
            for r in 0..robots as u16 {
                let fitted = !config.faults.absent_ground.contains(&r);
                let bus = Rc::new(RefCell::new(Bus::new(
                    fitted,
                    config.faults.bus,
                    fault_seed(seed, r),
                )));
                devices.push(Robot {
                    infrared: SimInfrared::default(),
                    ground: GroundModule::new(SimI2c(bus.clone()), Calibration::default()),
                    rab: RangeAndBearing::new(SimI2c(bus.clone()), RangeCalibration::default()),
                    wheels: SimWheels::default(),
                });
                boards.push(OnBus(bus));
            }
            simulate(machine, surroundings, at, boards, devices)
        }
        Mode::Direct => {
            let devices = (0..robots)
                .map(|_| Robot {
                    infrared: SimInfrared::default(),
                    ground: DirectGround::default(),
                    rab: DirectRab::default(),
                    wheels: SimWheels::default(),
                })
                .collect();
            let boards = (0..robots).map(|_| Direct).collect();
            simulate(machine, surroundings, at, boards, devices)
        }
    }
}

fn encode_error<T>(robot: u16, result: Result<T, LogError<EncodeError>>) -> Result<(), RunError> {
    match result {
        Err(LogError::Encode(error)) => Err(RunError::Encode { robot, error }),
        // A dropped frame is reported in the trace by an Overflow record.
        _ => Ok(()),
    }
}

fn simulate<B: Boards, S: Surroundings>(
    machine: &Machine,
    mut world: S,
    (run, seed, mission, traces): (u32, u64, MissionRecord, Traces),
    mut boards: Vec<B>,
    mut devices: Vec<SimRobot<B>>,
) -> Result<RunOutcome, RunError> {
    let n = world.robots();
    let steps = world.steps();
    let queues: Vec<TraceQueue<QUEUE_BYTES>> = (0..n).map(|_| TraceQueue::new()).collect();
    let mut loggers = Vec::with_capacity(n);
    let mut controllers = Vec::with_capacity(n);
    let mut sinks = vec![FrameBuffer::default(); n];
    let mut reports = vec![RobotReport::default(); n];
    let mut written = Vec::with_capacity(n);
    for (r, queue) in queues.iter().enumerate() {
        let id = r as u16;
        let writer = TraceWriter::new(id).map_err(|error| RunError::Encode { robot: id, error })?;
        let wrote = Rc::new(Cell::new(false));
        let mut logger = Logger::new(
            queue,
            TraceEncoder {
                writer,
                wrote: wrote.clone(),
                steps: traces == Traces::Kept,
            },
        );
        let controller = Controller::new(machine.clone(), id, robot_seed(seed, id));
        encode_error(id, logger.log(0, Entry::Header(&controller.header(run))))?;
        queue.transmit(&mut sinks[r]);
        wrote.set(false);
        loggers.push(logger);
        controllers.push(controller);
        written.push(wrote);
    }
    let mut broadcasting: Vec<Option<u16>> = vec![None; n];
    let mut readings: Vec<SensorReadings> = Vec::with_capacity(n);
    for _ in 0..steps {
        world.sense(&mut readings);
        for r in 0..n {
            let (device, board) = (&mut devices[r], &mut boards[r]);
            let seen = &readings[r];
            device.infrared.load(&seen.proximity, &seen.light);
            board.load_ground(&mut device.ground, seen.ground);
            for p in &seen.packets {
                if let Some(data) = broadcasting[p.sender as usize] {
                    board.deliver(&mut device.rab, Message::from_packet(data, p));
                }
            }
            let outcome = controllers[r].step(device, &mut loggers[r]);
            encode_error(r as u16, outcome.log_error.map_or(Ok(()), Err))?;
            reports[r].faulted_steps += outcome.faulted as u32;
            world.set_wheels(r, device.wheels.left, device.wheels.right)?;
            if written[r].replace(false) {
                queues[r].transmit(&mut sinks[r]);
            }
        }
        for (b, (board, device)) in broadcasting.iter_mut().zip(boards.iter().zip(&devices)) {
            *b = board.broadcasting(&device.rab);
        }
        world.step();
    }
    for r in 0..n {
        let end = controllers[r].end();
        encode_error(r as u16, loggers[r].log(steps, Entry::End(&end)))?;
        queues[r].transmit(&mut sinks[r]);
        reports[r].dropped_frames = loggers[r].dropped_total();
        reports[r].bus = boards[r].stats();
        reports[r].deliveries = world.deliveries(r);
    }
    Ok(RunOutcome {
        record: RunRecord {
            run,
            score: world.score(),
            robots: n as u16,
            steps,
        },
        mission,
        traces: sinks.into_iter().map(|s| s.0).collect(),
        robots: reports,
    })
}
