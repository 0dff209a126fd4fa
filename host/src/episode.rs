//! Episodes: one robot in one run, assembled from the records of run dumps.
//!
//! A run dump holds every robot's records (header, steps, faults, overflows, end), the run
//! record with the swarm's score and the mission record with the mission it was measured on (a
//! dump without one, written before missions were recorded, is foraging). A data set holds one
//! mission: a dump of another is refused. An episode is only usable when its trace is complete and is a
//! path its own machine could have produced; anything else is excluded and counted, never
//! patched, because a missing step would silently change the importance weight.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use pfsm_shared::trace::{
    DamageReport, Decoder, End, Header, MissionRecord, Overflow, Record, RunRecord, Step,
};
use pfsm_shared::{firing_probability, Action, Machine, State};

/// One robot in one run: the steps it logged and the score of its swarm.
#[derive(Clone, Debug, PartialEq)]
pub struct Episode {
    pub run: u32,
    pub robot: u16,
    /// The swarm's score F in this run.
    pub score: f64,
    /// The number of robots n in this run.
    pub robots: u16,
    pub steps: Vec<Step>,
}

impl Episode {
    /// The per-robot reward G_T = F / n.
    pub fn reward(&self) -> f64 {
        self.score / f64::from(self.robots)
    }
}

/// Why an episode cannot be used.
#[derive(Clone, Debug, PartialEq)]
pub enum Exclusion {
    /// The decoder found frames of this robot missing (`gaps`) or out of order (`regressions`).
    SequenceGap { gaps: u64, regressions: u64 },
    /// A step arrived with the wrong step number.
    StepIndex { expected: u32, found: u32 },
    /// The logger dropped frames.
    Overflow { step: u32, dropped: u32 },
    /// The robot's stream has no end record.
    MissingEnd,
    /// Fewer (or more) steps than the end record or the run record says.
    MissingSteps { expected: u32, found: usize },
    /// Records of a robot without a header: machine and run unknown.
    NoHeader,
    /// The dump has no run record, so the episode has no score.
    NoRunRecord,
    /// The steps are not a path the machine could have taken.
    Impossible { step: usize, why: Impossibility },
}

/// How a logged step contradicts the machine that ran.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Impossibility {
    /// The first step is not an entering step of the initial state.
    BadStart,
    /// A state the machine does not have.
    NoSuchState { state: u8 },
    /// A transition the state does not have.
    NoSuchTransition { state: u8, transition: u8 },
    /// A transition fired on an entering step, where no condition is evaluated.
    FiredOnEntering,
    /// After a transition fired the next step is not an entering step of its destination.
    WrongSuccessor { expected: u8, found: u8 },
    /// Without a transition the state changed or was entered again.
    UnexpectedChange,
    /// The machine gives the logged action probability 0 under the logged observation.
    ZeroProbability { state: u8, action: Action },
}

impl fmt::Display for Impossibility {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Impossibility::BadStart => write!(f, "does not start by entering state 0"),
            Impossibility::NoSuchState { state } => write!(f, "state {state} does not exist"),
            Impossibility::NoSuchTransition { state, transition } => {
                write!(f, "transition {state}.{transition} does not exist")
            }
            Impossibility::FiredOnEntering => write!(f, "a transition fired on an entering step"),
            Impossibility::WrongSuccessor { expected, found } => write!(
                f,
                "after the transition the robot should enter state {expected}, found state {found}"
            ),
            Impossibility::UnexpectedChange => {
                write!(f, "the state changed without a transition")
            }
            Impossibility::ZeroProbability { state, action } => write!(
                f,
                "state {state} gives the logged action {} probability 0",
                action_name(action)
            ),
        }
    }
}

/// An action in words: `stay` or `transition k`.
pub fn action_name(action: Action) -> String {
    match action {
        Action::Stay => "stay".to_string(),
        Action::Take(k) => format!("transition {k}"),
    }
}

impl fmt::Display for Exclusion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Exclusion::SequenceGap { gaps, regressions } => write!(
                f,
                "{gaps} sequence gap(s), {regressions} frame(s) out of order"
            ),
            Exclusion::StepIndex { expected, found } => {
                write!(f, "step {found} arrived where step {expected} was due")
            }
            Exclusion::Overflow { step, dropped } => {
                write!(
                    f,
                    "logger overflow before step {step} ({dropped} frames dropped)"
                )
            }
            Exclusion::MissingEnd => write!(f, "no end record"),
            Exclusion::MissingSteps { expected, found } => {
                write!(f, "{found} steps logged, {expected} expected")
            }
            Exclusion::NoHeader => write!(f, "no header"),
            Exclusion::NoRunRecord => write!(f, "the dump has no run record"),
            Exclusion::Impossible { step, why } => write!(f, "step {step}: {why}"),
        }
    }
}

/// An excluded episode, where it came from and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Excluded {
    pub path: PathBuf,
    pub run: Option<u32>,
    pub robot: u16,
    pub why: Exclusion,
}

/// What one dump contributed.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct DumpReport {
    pub path: PathBuf,
    pub run: Option<u32>,
    /// Episodes used.
    pub episodes: usize,
    /// Episodes excluded (listed in [`Dataset::excluded`]).
    pub excluded: usize,
    /// Frames the decoder could not read (broken COBS, bad CRC, oversized, malformed).
    pub damaged_frames: u64,
    /// Frames with a tag this version does not know.
    pub unknown_frames: u64,
    /// Bytes after the last frame delimiter (a dump cut short).
    pub truncated_bytes: u64,
    /// Sequence gaps over all robots.
    pub gaps: u64,
    /// Device faults logged by the robots (the steps stay usable).
    pub faults: usize,
    /// Overflow records.
    pub overflows: usize,
}

/// Why the dumps cannot be read as one data set.
#[derive(Debug)]
pub enum LoadError {
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// An episode ran a different machine than the first one read.
    MachineMismatch {
        path: PathBuf,
        run: u32,
        robot: u16,
        expected: Box<Machine>,
        found: Box<Machine>,
    },
    /// Two robots' headers in one dump name different runs, or the run record another run.
    RunMismatch {
        path: PathBuf,
        expected: u32,
        found: u32,
    },
    /// A dump with two run records.
    SecondRunRecord { path: PathBuf },
    /// A dump with two mission records.
    SecondMissionRecord { path: PathBuf },
    /// A dump measured on another mission, or with other settings, than the first one read.
    MissionMismatch {
        path: PathBuf,
        first: PathBuf,
        expected: Box<MissionRecord>,
        found: Box<MissionRecord>,
    },
    /// A run record claims no robots, so the per-robot reward F / n is undefined.
    NoRobots { path: PathBuf, run: u32 },
    /// The same robot of the same run appears twice.
    DuplicateEpisode {
        path: PathBuf,
        first: PathBuf,
        run: u32,
        robot: u16,
    },
    /// The same run appears in two dumps.
    DuplicateRun {
        path: PathBuf,
        first: PathBuf,
        run: u32,
    },
    /// Nothing usable was read.
    NoEpisodes { excluded: usize },
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LoadError::Io { path, source } => write!(f, "{}: {source}", path.display()),
            LoadError::MachineMismatch {
                path,
                run,
                robot,
                expected,
                found,
            } => write!(
                f,
                "{}: run {run}, robot {robot} ran `{found}`, but the other episodes ran `{expected}`; \
                 estimate each machine from its own dumps",
                path.display()
            ),
            LoadError::RunMismatch {
                path,
                expected,
                found,
            } => write!(
                f,
                "{}: records of run {found} in the dump of run {expected}",
                path.display()
            ),
            LoadError::SecondRunRecord { path } => {
                write!(f, "{}: a second run record in one dump", path.display())
            }
            LoadError::SecondMissionRecord { path } => {
                write!(f, "{}: a second mission record in one dump", path.display())
            }
            LoadError::MissionMismatch {
                path,
                first,
                expected,
                found,
            } if expected.mission != found.mission => write!(
                f,
                "{}: a run of the {} mission, but {} is a run of the {} mission; \
                 estimate each mission from its own dumps",
                path.display(),
                found.mission,
                first.display(),
                expected.mission
            ),
            LoadError::MissionMismatch {
                path,
                first,
                expected,
                found,
            } => write!(
                f,
                "{}: a {} run with other settings ({found:?}) than {} ({expected:?}); \
                 estimate each setting from its own dumps",
                path.display(),
                found.mission,
                first.display()
            ),
            LoadError::NoRobots { path, run } => {
                write!(f, "{}: run {run} has 0 robots", path.display())
            }
            LoadError::DuplicateEpisode {
                path,
                first,
                run,
                robot,
            } => write!(
                f,
                "{}: run {run}, robot {robot} was already read from {}",
                path.display(),
                first.display()
            ),
            LoadError::DuplicateRun { path, first, run } => write!(
                f,
                "{}: run {run} was already read from {}",
                path.display(),
                first.display()
            ),
            LoadError::NoEpisodes { excluded } => {
                write!(f, "no usable episode ({excluded} excluded)")
            }
        }
    }
}

impl std::error::Error for LoadError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LoadError::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// The episodes of one machine, with what was left out.
#[derive(Clone, Debug, PartialEq)]
pub struct Dataset {
    /// The machine every episode ran (the behaviour machine).
    pub machine: Machine,
    /// Usable episodes, ordered by run and robot (so the order of the files does not matter).
    pub episodes: Vec<Episode>,
    /// Every run with a run record, ordered by run: the naive estimate averages their scores.
    pub runs: Vec<RunRecord>,
    pub excluded: Vec<Excluded>,
    pub dumps: Vec<DumpReport>,
    /// The firings name their destination only (imported AutoMoDe traces, whose manifest says
    /// `"firings": "destination"`): a firing's probability is then that of reaching its
    /// destination, summed over the state's transitions that lead there.
    pub destination_firings: bool,
    /// The mission every run was measured on, with its settings.
    pub mission: MissionRecord,
}

/// The mission of a dump without a mission record: foraging, the only mission before the
/// record existed, with its scenario's settings.
pub fn unrecorded_mission() -> MissionRecord {
    sim_hal::Mission::foraging().record()
}

impl Dataset {
    /// How the mission's reward events show in a robot's trace.
    pub fn reward_detector(&self) -> sim_hal::RewardDetector {
        sim_hal::Mission::of(self.mission.mission).reward_detector()
    }

    /// Mean swarm score over the runs.
    pub fn mean_score(&self) -> f64 {
        self.runs.iter().map(|r| r.score).sum::<f64>() / self.runs.len() as f64
    }

    /// Mean per-robot reward Ḡ_T = mean of F / n over the runs.
    pub fn mean_reward(&self) -> f64 {
        self.runs
            .iter()
            .map(|r| r.score / f64::from(r.robots))
            .sum::<f64>()
            / self.runs.len() as f64
    }

    /// Mean swarm size n̄ over the runs: a per-robot estimate times n̄ is a swarm score.
    pub fn mean_robots(&self) -> f64 {
        self.runs.iter().map(|r| f64::from(r.robots)).sum::<f64>() / self.runs.len() as f64
    }
}

/// One robot's records while a dump is read.
#[derive(Default)]
struct Stream {
    header: Option<Header>,
    steps: Vec<Step>,
    end: Option<End>,
    overflow: Option<Overflow>,
    /// The first step whose number is not the next one due: (due, found).
    misnumbered: Option<(u32, u32)>,
    /// Records seen before the header.
    orphan: bool,
    faults: usize,
    overflows: usize,
}

/// Collects dumps one by one into a [`Dataset`].
#[derive(Default)]
pub struct DatasetBuilder {
    machine: Option<Machine>,
    episodes: BTreeMap<(u32, u16), (Episode, PathBuf)>,
    runs: BTreeMap<u32, (RunRecord, PathBuf)>,
    /// The mission of the first run read, and its dump.
    mission: Option<(MissionRecord, PathBuf)>,
    excluded: Vec<Excluded>,
    dumps: Vec<DumpReport>,
}

impl DatasetBuilder {
    pub fn new() -> Self {
        Self::default()
    }

    /// Reads, decodes and adds the dump file at `path`.
    pub fn add_file(&mut self, path: &Path) -> Result<(), LoadError> {
        let bytes = std::fs::read(path).map_err(|source| LoadError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        self.add_bytes(path, &bytes)
    }

    /// Decodes and adds the dump `bytes`, read from `path`.
    pub fn add_bytes(&mut self, path: &Path, bytes: &[u8]) -> Result<(), LoadError> {
        // Streamed: records are large (a header holds a machine), so they are not collected.
        let mut decoder = Decoder::new(bytes);
        let (streams, run_record, mission) = read_streams(path, &mut decoder)?;
        let damage = decoder.finish();
        self.add_streams(path, streams, (run_record, mission), &damage)
    }

    /// Adds the decoded records of the dump at `path` with the decoder's damage report (the path
    /// names the dump in reports and errors).
    pub fn add_dump(
        &mut self,
        path: &Path,
        records: impl IntoIterator<Item = Record>,
        damage: &DamageReport,
    ) -> Result<(), LoadError> {
        let (streams, run_record, mission) = read_streams(path, records)?;
        self.add_streams(path, streams, (run_record, mission), damage)
    }

    fn add_streams(
        &mut self,
        path: &Path,
        streams: BTreeMap<u16, Stream>,
        (run_record, mission): (Option<RunRecord>, Option<MissionRecord>),
        damage: &DamageReport,
    ) -> Result<(), LoadError> {
        let mut report = DumpReport {
            path: path.to_path_buf(),
            damaged_frames: damage.cobs_errors
                + damage.oversized
                + damage.bad_crc
                + damage.malformed,
            unknown_frames: damage.unknown_tags,
            truncated_bytes: damage.truncated_tail,
            gaps: damage.sequence_gaps,
            faults: streams.values().map(|s| s.faults).sum(),
            overflows: streams.values().map(|s| s.overflows).sum(),
            ..DumpReport::default()
        };
        let run = run_record.map(|r| r.run).or_else(|| {
            streams
                .values()
                .find_map(|s| s.header.as_ref())
                .map(|h| h.run)
        });
        report.run = run;
        if run_record.is_some() || mission.is_some() {
            let mission = mission.unwrap_or_else(unrecorded_mission);
            match &self.mission {
                None => self.mission = Some((mission, path.to_path_buf())),
                Some((expected, first)) if *expected != mission => {
                    return Err(LoadError::MissionMismatch {
                        path: path.to_path_buf(),
                        first: first.clone(),
                        expected: Box::new(*expected),
                        found: Box::new(mission),
                    })
                }
                Some(_) => {}
            }
        }
        if let Some(record) = run_record {
            if record.robots == 0 {
                return Err(LoadError::NoRobots {
                    path: path.to_path_buf(),
                    run: record.run,
                });
            }
            if let Some((_, first)) = self.runs.get(&record.run) {
                return Err(LoadError::DuplicateRun {
                    path: path.to_path_buf(),
                    first: first.clone(),
                    run: record.run,
                });
            }
            self.runs.insert(record.run, (record, path.to_path_buf()));
        }

        for (robot, stream) in streams {
            let Some(header) = stream.header.clone() else {
                self.exclude(&mut report, path, run, robot, Exclusion::NoHeader);
                continue;
            };
            if let Some(run) = run {
                if header.run != run {
                    return Err(LoadError::RunMismatch {
                        path: path.to_path_buf(),
                        expected: run,
                        found: header.run,
                    });
                }
            }
            match &self.machine {
                None => self.machine = Some(header.machine.clone()),
                Some(m) if *m != header.machine => {
                    return Err(LoadError::MachineMismatch {
                        path: path.to_path_buf(),
                        run: header.run,
                        robot,
                        expected: Box::new(m.clone()),
                        found: Box::new(header.machine),
                    })
                }
                Some(_) => {}
            }
            if let Some((_, first)) = self.episodes.get(&(header.run, robot)) {
                return Err(LoadError::DuplicateEpisode {
                    path: path.to_path_buf(),
                    first: first.clone(),
                    run: header.run,
                    robot,
                });
            }
            let sequence = damage
                .robot(robot)
                .map_or((0, 0), |r| (r.gaps, r.regressions));
            match check(&stream, sequence, &header.machine, run_record.as_ref()) {
                Err(why) => self.exclude(&mut report, path, Some(header.run), robot, why),
                Ok(record) => {
                    report.episodes += 1;
                    let episode = Episode {
                        run: header.run,
                        robot,
                        score: record.score,
                        robots: record.robots,
                        steps: stream.steps,
                    };
                    self.episodes
                        .insert((header.run, robot), (episode, path.to_path_buf()));
                }
            }
        }
        self.dumps.push(report);
        Ok(())
    }

    fn exclude(
        &mut self,
        report: &mut DumpReport,
        path: &Path,
        run: Option<u32>,
        robot: u16,
        why: Exclusion,
    ) {
        report.excluded += 1;
        self.excluded.push(Excluded {
            path: path.to_path_buf(),
            run,
            robot,
            why,
        });
    }

    /// The data set, or an error when no episode is usable.
    pub fn finish(self) -> Result<Dataset, LoadError> {
        let excluded = self.excluded.len();
        let Some(machine) = self.machine else {
            return Err(LoadError::NoEpisodes { excluded });
        };
        if self.episodes.is_empty() {
            return Err(LoadError::NoEpisodes { excluded });
        }
        Ok(Dataset {
            machine,
            episodes: self.episodes.into_values().map(|(e, _)| e).collect(),
            runs: self.runs.into_values().map(|(r, _)| r).collect(),
            excluded: self.excluded,
            dumps: self.dumps,
            destination_firings: false,
            mission: self
                .mission
                .map_or_else(unrecorded_mission, |(mission, _)| mission),
        })
    }
}

/// Sorts the records of one dump into per-robot streams, and finds its run and mission records.
fn read_streams(
    path: &Path,
    records: impl IntoIterator<Item = Record>,
) -> Result<DumpRecords, LoadError> {
    let mut streams: BTreeMap<u16, Stream> = BTreeMap::new();
    let mut run_record: Option<RunRecord> = None;
    let mut mission_record: Option<MissionRecord> = None;
    for record in records {
        match record {
            Record::Mission(mission) => {
                if mission_record.is_some() {
                    return Err(LoadError::SecondMissionRecord {
                        path: path.to_path_buf(),
                    });
                }
                mission_record = Some(mission);
            }
            Record::Run(run) => {
                if run_record.is_some() {
                    return Err(LoadError::SecondRunRecord {
                        path: path.to_path_buf(),
                    });
                }
                run_record = Some(run);
            }
            Record::Header(h) => {
                let robot = h.robot;
                streams.entry(robot).or_default().header = Some(h);
            }
            Record::Step { robot, index, step } => {
                let stream = streams.entry(robot).or_default();
                stream.orphan |= stream.header.is_none();
                let due = stream.steps.len() as u32;
                if index != due && stream.misnumbered.is_none() {
                    stream.misnumbered = Some((due, index));
                }
                stream.steps.push(step);
            }
            Record::Fault { robot, .. } => streams.entry(robot).or_default().faults += 1,
            Record::Overflow { robot, overflow } => {
                let stream = streams.entry(robot).or_default();
                stream.overflows += 1;
                stream.overflow.get_or_insert(overflow);
            }
            Record::End { robot, end } => streams.entry(robot).or_default().end = Some(end),
        }
    }
    Ok((streams, run_record, mission_record))
}

/// A dump's robot streams, run record and mission record.
type DumpRecords = (
    BTreeMap<u16, Stream>,
    Option<RunRecord>,
    Option<MissionRecord>,
);

/// Checks that a stream is complete and that its machine could have produced it.
fn check(
    stream: &Stream,
    (gaps, regressions): (u64, u64),
    machine: &Machine,
    run: Option<&RunRecord>,
) -> Result<RunRecord, Exclusion> {
    if stream.orphan {
        return Err(Exclusion::NoHeader);
    }
    if gaps > 0 || regressions > 0 {
        return Err(Exclusion::SequenceGap { gaps, regressions });
    }
    if let Some((expected, found)) = stream.misnumbered {
        return Err(Exclusion::StepIndex { expected, found });
    }
    if let Some(o) = stream.overflow {
        return Err(Exclusion::Overflow {
            step: o.step,
            dropped: o.dropped,
        });
    }
    let Some(end) = stream.end else {
        return Err(Exclusion::MissingEnd);
    };
    let found = stream.steps.len();
    if found != end.steps as usize {
        return Err(Exclusion::MissingSteps {
            expected: end.steps,
            found,
        });
    }
    let Some(run) = run else {
        return Err(Exclusion::NoRunRecord);
    };
    if found != run.steps as usize {
        return Err(Exclusion::MissingSteps {
            expected: run.steps,
            found,
        });
    }
    check_path(&stream.steps, machine)
        .map_err(|(step, why)| Exclusion::Impossible { step, why })?;
    Ok(*run)
}

/// Checks each step against AutoMoDe's semantics: start by entering state 0; a fired
/// transition leads to an entering step of its destination; otherwise the state stays and is
/// not entered again; and the logged action has positive probability.
pub fn check_path(steps: &[Step], machine: &Machine) -> Result<(), (usize, Impossibility)> {
    let mut previous: Option<(u8, Option<u8>)> = None;
    for (t, step) in steps.iter().enumerate() {
        let Some(state) = machine.state(step.state as usize) else {
            return Err((t, Impossibility::NoSuchState { state: step.state }));
        };
        match previous {
            None if step.state != 0 || !step.entering => return Err((t, Impossibility::BadStart)),
            None => {}
            Some((from, Some(k))) => {
                let expected = machine.states()[from as usize].transitions[k as usize].destination;
                if step.state != expected || !step.entering {
                    return Err((
                        t,
                        Impossibility::WrongSuccessor {
                            expected,
                            found: step.state,
                        },
                    ));
                }
            }
            Some((from, None)) if step.state != from || step.entering => {
                return Err((t, Impossibility::UnexpectedChange));
            }
            Some((_, None)) => {}
        }
        let action = match step.fired {
            Some(k) if (k as usize) >= state.transitions.len() => {
                return Err((
                    t,
                    Impossibility::NoSuchTransition {
                        state: step.state,
                        transition: k,
                    },
                ))
            }
            Some(_) if step.entering => return Err((t, Impossibility::FiredOnEntering)),
            Some(k) => Action::Take(k),
            None => Action::Stay,
        };
        if !possible(state, step, action) {
            return Err((
                t,
                Impossibility::ZeroProbability {
                    state: step.state,
                    action,
                },
            ));
        }
        previous = Some((step.state, step.fired));
    }
    Ok(())
}

/// Reads the dump files `files` into one data set (directories are expanded by
/// [`crate::dump::expand`]).
pub fn load(files: &[PathBuf]) -> Result<Dataset, LoadError> {
    let mut builder = DatasetBuilder::new();
    for path in files {
        builder.add_file(path)?;
    }
    let mut data = builder.finish()?;
    data.destination_firings = files
        .iter()
        .any(|f| crate::import::destination_firings(f.parent().unwrap_or(Path::new("."))));
    Ok(data)
}

/// Whether `state` can take `action` at `step`. With a random order and first success winning,
/// P(take k) > 0 exactly when q_k > 0, and P(stay) > 0 exactly when every q_j < 1 (see
/// [`pfsm_shared::TransitionDistribution`]); checking the q's directly is much cheaper than the
/// whole distribution, and this runs on every logged step.
fn possible(state: &State, step: &Step, action: Action) -> bool {
    if step.entering {
        return action == Action::Stay;
    }
    let q = |t: &pfsm_shared::Transition| firing_probability(&t.condition, step.observation);
    match action {
        Action::Stay => state.transitions.iter().all(|t| q(t) < 1.0),
        Action::Take(k) => state
            .transitions
            .get(k as usize)
            .is_some_and(|t| q(t) > 0.0),
    }
}
