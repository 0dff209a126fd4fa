//! AutoMoDe's execution traces as text: what `automode_main -t` prints, and the analyzer's log
//! files (a `--fsm-config <id> <machine>` line, then several such outputs).
//!
//! [`parse`] reads the text into runs of robot blocks without knowing the machine; [`Log::check`]
//! then checks every block against the machine and turns it into the project's steps. The
//! format, the mapping and its quirks are in `docs/automode-import.md`.

use std::fmt;
use std::path::{Path, PathBuf};

use pfsm_shared::trace::Step;
use pfsm_shared::{Ground, Machine, Observation, State};

/// A firing as printed: `--c<j> <j> 1 <p> --a <A>`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Firing {
    /// `j`: the first true condition in AutoMoDe's memory order, which is the transition taken
    /// only when `true_conditions` is 1.
    pub index: u8,
    /// `p`: the probability of that condition's Bernoulli draw.
    pub probability: f64,
    /// `A`: how many of the state's conditions were true this tick (1 when not printed).
    pub true_conditions: u8,
}

/// One trace line: `--t <tick> --s<state> <behaviour> [firing] --n <n> --f <ground>`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tick {
    /// 1-based line number in its file.
    pub line: u32,
    /// The state after this tick's transition.
    pub state: u8,
    pub behaviour: u8,
    pub firing: Option<Firing>,
    pub neighbours: u8,
    pub ground: Ground,
}

/// One robot's block: ticks 0, 1, 2, … in order.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Block {
    pub ticks: Vec<Tick>,
}

/// One run: a `Score` line and its robot blocks.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// Line of the `Score` line.
    pub score_line: u32,
    pub score: f64,
    /// The ARGoS seed from `[INFO] Using random seed = S` before the run, if printed.
    pub seed: Option<u64>,
    pub robots: Vec<Block>,
}

impl Run {
    /// Ticks per robot (all blocks have the same length).
    pub fn ticks(&self) -> usize {
        self.robots.first().map_or(0, |b| b.ticks.len())
    }
}

/// A parsed file.
#[derive(Clone, Debug, PartialEq)]
pub struct Log {
    pub path: PathBuf,
    /// The machine of a `--fsm-config` first line, with its text.
    pub machine: Option<(Machine, String)>,
    pub runs: Vec<Run>,
}

/// A refused file: which, where, why.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportError {
    pub path: PathBuf,
    /// 1-based line, when the fault is on one line.
    pub line: Option<u32>,
    pub reason: String,
}

impl fmt::Display for ImportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{line}: {}", self.path.display(), self.reason),
            None => write!(f, "{}: {}", self.path.display(), self.reason),
        }
    }
}

impl std::error::Error for ImportError {}

/// The text of a file: gzip-compressed content (magic bytes 1f 8b) is decompressed, anything
/// else is taken as it is.
pub fn read_text(path: &Path) -> Result<Vec<u8>, ImportError> {
    let error = |reason: String| ImportError {
        path: path.to_path_buf(),
        line: None,
        reason,
    };
    let bytes = std::fs::read(path).map_err(|e| error(format!("cannot read: {e}")))?;
    decompress(&bytes).map_err(error)
}

/// `bytes`, gunzipped if they are gzip (every member of a multi-member stream).
pub fn decompress(bytes: &[u8]) -> Result<Vec<u8>, String> {
    if !bytes.starts_with(&[0x1f, 0x8b]) {
        return Ok(bytes.to_vec());
    }
    let mut out = Vec::with_capacity(bytes.len() * 12);
    let mut decoder = flate2::read::MultiGzDecoder::new(bytes);
    std::io::Read::read_to_end(&mut decoder, &mut out)
        .map_err(|e| format!("gzip content cannot be decompressed: {e}"))?;
    Ok(out)
}

/// What a trace line looks like, for error messages.
const LINE_SHAPE: &str =
    "`--t <tick> --s<state> <behaviour> [--c<j> <j> 1 <p> --a <A>] --n <neighbours> --f <ground>`";

/// The space-separated fields of one line.
struct Fields<'a> {
    rest: &'a [u8],
}

impl<'a> Fields<'a> {
    fn next(&mut self) -> Option<&'a [u8]> {
        let start = self.rest.iter().position(|&b| b != b' ' && b != b'\t')?;
        let rest = &self.rest[start..];
        let end = rest
            .iter()
            .position(|&b| b == b' ' || b == b'\t')
            .unwrap_or(rest.len());
        self.rest = &rest[end..];
        Some(&rest[..end])
    }

    fn peek(&self) -> Option<&'a [u8]> {
        Fields { rest: self.rest }.next()
    }
}

fn show(token: &[u8]) -> String {
    String::from_utf8_lossy(token).into_owned()
}

/// A decimal integer of at most `max`.
fn integer(token: &[u8], max: u64, what: &str) -> Result<u64, String> {
    if token.is_empty() || token.len() > 20 || !token.iter().all(u8::is_ascii_digit) {
        return Err(format!("{what} `{}` is not a whole number", show(token)));
    }
    let mut v: u64 = 0;
    for &d in token {
        v = v
            .checked_mul(10)
            .and_then(|v| v.checked_add(u64::from(d - b'0')))
            .ok_or_else(|| format!("{what} `{}` is too large", show(token)))?;
    }
    if v > max {
        return Err(format!("{what} {v} is above {max}"));
    }
    Ok(v)
}

fn number(token: &[u8], what: &str) -> Result<f64, String> {
    let v: f64 = std::str::from_utf8(token)
        .ok()
        .and_then(|s| s.parse().ok())
        .ok_or_else(|| format!("{what} `{}` is not a number", show(token)))?;
    if !v.is_finite() {
        return Err(format!("{what} `{}` is not finite", show(token)));
    }
    Ok(v)
}

/// The ground class of a `--f` value: the reference model reads 0, 0.5 or 1, nothing else.
fn ground(token: &[u8]) -> Result<Ground, String> {
    match token {
        b"0" => return Ok(Ground::Black),
        b"0.5" => return Ok(Ground::Gray),
        b"1" => return Ok(Ground::White),
        _ => {}
    }
    let v = number(token, "ground value")?;
    if v == 0.0 {
        Ok(Ground::Black)
    } else if v == 0.5 {
        Ok(Ground::Gray)
    } else if v == 1.0 {
        Ok(Ground::White)
    } else {
        Err(format!(
            "ground value {} is not one of 0, 0.5, 1 (the reference model's readings)",
            show(token)
        ))
    }
}

fn expect<'a>(fields: &mut Fields<'a>, flag: &str) -> Result<&'a [u8], String> {
    match fields.next() {
        Some(t) if t == flag.as_bytes() => fields
            .next()
            .ok_or_else(|| format!("`{flag}` has no value")),
        Some(t) => Err(format!("expected `{flag}`, found `{}`", show(t))),
        None => Err(format!("the line ends where `{flag}` is due")),
    }
}

/// An index glued to its flag, e.g. the 3 of `--s3`.
fn glued(token: &[u8], flag: &str, max: u64, what: &str) -> Result<u64, String> {
    integer(&token[flag.len()..], max, what)
}

/// Parses one trace line (starting with `--t`) into its tick number and contents.
fn trace_line(text: &[u8], line: u32) -> Result<(u32, Tick), String> {
    let mut f = Fields { rest: text };
    let tick = integer(expect(&mut f, "--t")?, u64::from(u32::MAX), "tick")? as u32;
    let s = f.next().ok_or("the line ends where `--s<state>` is due")?;
    if !s.starts_with(b"--s") {
        return Err(format!("expected `--s<state>`, found `{}`", show(s)));
    }
    let state = glued(s, "--s", 255, "state index")? as u8;
    let behaviour = integer(
        f.next().ok_or("`--s<state>` has no behaviour id")?,
        255,
        "behaviour id",
    )? as u8;
    let mut firing = None;
    if let Some(c) = f.peek().filter(|c| c.starts_with(b"--c")) {
        f.next();
        let index = glued(c, "--c", 255, "transition index")? as u8;
        let mut value = |what: &str| f.next().ok_or(format!("`--c` has no {what}"));
        integer(value("repeated index")?, 255, "repeated transition index")?;
        let truth = value("truth value")?;
        if truth != b"1" {
            return Err(format!(
                "a `--c` condition is printed with value `{}`: AutoMoDe prints only true ones (1)",
                show(truth)
            ));
        }
        let probability = number(value("probability")?, "probability")?;
        if !(0.0..=1.0).contains(&probability) {
            return Err(format!("probability {probability} is outside [0, 1]"));
        }
        let mut true_conditions = 1;
        if f.peek() == Some(b"--a") {
            let a = expect(&mut f, "--a")?;
            true_conditions = integer(a, 255, "number of true conditions")? as u8;
            if true_conditions == 0 {
                return Err(
                    "`--a 0`: a transition fired, so at least one condition was true".into(),
                );
            }
        }
        firing = Some(Firing {
            index,
            probability,
            true_conditions,
        });
    }
    let neighbours = integer(expect(&mut f, "--n")?, 255, "neighbour count")? as u8;
    let ground = ground(expect(&mut f, "--f")?)?;
    if let Some(extra) = f.next() {
        return Err(format!(
            "unexpected `{}` after the ground value",
            show(extra)
        ));
    }
    Ok((
        tick,
        Tick {
            line,
            state,
            behaviour,
            firing,
            neighbours,
            ground,
        },
    ))
}

/// A cursor over one line for [`quick_line`].
struct Cursor<'a> {
    text: &'a [u8],
    at: usize,
}

impl Cursor<'_> {
    fn literal(&mut self, s: &[u8]) -> Option<()> {
        let end = self.at + s.len();
        (self.text.get(self.at..end)? == s).then(|| self.at = end)
    }

    /// A decimal of 1 to 9 digits (so it fits u32 without a check).
    fn digits(&mut self) -> Option<u32> {
        let start = self.at;
        let mut v: u32 = 0;
        while let Some(&d) = self.text.get(self.at).filter(|d| d.is_ascii_digit()) {
            if self.at - start == 9 {
                return None;
            }
            v = v * 10 + u32::from(d - b'0');
            self.at += 1;
        }
        (self.at > start).then_some(v)
    }

    fn byte(&mut self) -> Option<u8> {
        self.digits().and_then(|v| u8::try_from(v).ok())
    }
}

/// The usual shape of a trace line, single spaces and every field present, read without
/// tokenising; `None` for anything else, which [`trace_line`] then reads (or refuses, with the
/// reason). Accepts only lines [`trace_line`] reads the same way.
fn quick_line(text: &[u8], line: u32) -> Option<(u32, Tick)> {
    let mut c = Cursor { text, at: 0 };
    c.literal(b"--t ")?;
    let tick = c.digits()?;
    c.literal(b" --s")?;
    let state = c.byte()?;
    c.literal(b" ")?;
    let behaviour = c.byte()?;
    c.literal(b" ")?;
    let mut firing = None;
    if c.literal(b"--c").is_some() {
        let index = c.byte()?;
        c.literal(b" ")?;
        c.byte()?;
        c.literal(b" 1 ")?;
        let start = c.at;
        let len = c.text[start..].iter().position(|&b| b == b' ')?;
        c.at += len;
        let probability: f64 = std::str::from_utf8(&c.text[start..c.at])
            .ok()?
            .parse()
            .ok()?;
        if !(0.0..=1.0).contains(&probability) {
            return None;
        }
        c.literal(b" --a ")?;
        let true_conditions = c.byte().filter(|&a| a > 0)?;
        c.literal(b" ")?;
        firing = Some(Firing {
            index,
            probability,
            true_conditions,
        });
    }
    c.literal(b"--n ")?;
    let neighbours = c.byte()?;
    c.literal(b" --f ")?;
    let rest = &c.text[c.at..];
    let end = rest.iter().position(|&b| b == b' ').unwrap_or(rest.len());
    let ground = match &rest[..end] {
        b"0" => Ground::Black,
        b"0.5" => Ground::Gray,
        b"1" => Ground::White,
        _ => return None,
    };
    if !rest[end..].iter().all(|&b| b == b' ') {
        return None;
    }
    Some((
        tick,
        Tick {
            line,
            state,
            behaviour,
            firing,
            neighbours,
            ground,
        },
    ))
}

/// The machine of a `--fsm-config [<id>] <machine>` line.
fn config_line(text: &str) -> Result<(Machine, String), String> {
    let rest = text
        .trim()
        .strip_prefix("--fsm-config")
        .unwrap_or("")
        .trim();
    let rest = match rest.split_once(char::is_whitespace) {
        Some((id, tail)) if !id.starts_with("--") => tail.trim(),
        _ => rest,
    };
    let machine = pfsm_shared::parse(rest).map_err(|e| format!("invalid machine: {e}"))?;
    Ok((machine, rest.to_string()))
}

/// A run being read.
struct Open {
    run: Run,
    /// Number of the last tick of the current block.
    last: Option<u32>,
}

/// Checks a finished run: at least one robot, every block as long as the first.
fn close(open: Open) -> Result<Run, (u32, String)> {
    let run = open.run;
    let Some(first) = run.robots.first() else {
        return Err((run.score_line, "this run has no trace lines".into()));
    };
    let len = first.ticks.len();
    for (k, block) in run.robots.iter().enumerate() {
        if block.ticks.len() != len {
            return Err((
                block.ticks[0].line,
                format!(
                    "robot block {k} of this run has {} ticks, block 0 has {len}: blocks must \
                     have equal length",
                    block.ticks.len()
                ),
            ));
        }
    }
    if run.robots.len() > usize::from(u16::MAX) {
        return Err((
            run.score_line,
            format!(
                "{} robots: at most 65535 fit the trace format",
                run.robots.len()
            ),
        ));
    }
    Ok(run)
}

/// Parses a file's text (already decompressed): runs and blocks, each line's syntax, tick order
/// and block lengths. The machine is not needed yet: see [`Log::check`].
pub fn parse(path: &Path, text: &[u8]) -> Result<Log, ImportError> {
    let fail = |line: u32, reason: String| ImportError {
        path: path.to_path_buf(),
        line: Some(line),
        reason,
    };
    let mut log = Log {
        path: path.to_path_buf(),
        machine: None,
        runs: Vec::new(),
    };
    let mut open: Option<Open> = None;
    let mut seed: Option<u64> = None;
    let mut at: u32 = 0;
    for raw in text.split(|&b| b == b'\n') {
        at += 1;
        let line = raw.strip_suffix(b"\r").unwrap_or(raw);
        if line.starts_with(b"--t") {
            let Some(o) = open.as_mut() else {
                return Err(fail(
                    at,
                    "trace line outside a run: no `Score` line before it".into(),
                ));
            };
            let fast = quick_line(line, at);
            let (tick, parsed) = fast
                .map_or_else(|| trace_line(line, at), Ok)
                .map_err(|why| {
                    fail(
                        at,
                        format!("malformed trace line ({why}); a trace line is {LINE_SHAPE}"),
                    )
                })?;
            match (o.last, tick) {
                (_, 0) => o.run.robots.push(Block::default()),
                (Some(last), t) if Some(t) == last.checked_add(1) => {}
                (Some(last), t) => {
                    return Err(fail(
                        at,
                        format!(
                            "tick {t} follows tick {last}: a robot's ticks must run 0, 1, 2, …"
                        ),
                    ))
                }
                (None, t) => {
                    return Err(fail(
                        at,
                        format!("a robot block starts at tick {t}: blocks start at tick 0"),
                    ))
                }
            }
            o.last = Some(tick);
            if let Some(block) = o.run.robots.last_mut() {
                block.ticks.push(parsed);
            }
        } else if let Some(rest) = line
            .strip_prefix(b"Score")
            .filter(|r| r.is_empty() || r[0] == b' ' || r[0] == b'\t')
        {
            if let Some(o) = open.take() {
                log.runs.push(close(o).map_err(|(l, why)| fail(l, why))?);
            }
            let mut f = Fields { rest };
            let score = f
                .next()
                .ok_or_else(|| "the `Score` line has no score".to_string())
                .and_then(|t| number(t, "score"))
                .map_err(|why| fail(at, why))?;
            if let Some(extra) = f.next() {
                return Err(fail(
                    at,
                    format!("unexpected `{}` after the score", show(extra)),
                ));
            }
            open = Some(Open {
                run: Run {
                    score_line: at,
                    score,
                    seed: seed.take(),
                    robots: Vec::new(),
                },
                last: None,
            });
        } else if line.starts_with(b"[INFO]") {
            if let Some(o) = open.take() {
                log.runs.push(close(o).map_err(|(l, why)| fail(l, why))?);
            }
            if let Some(s) = line
                .strip_prefix(b"[INFO] Using random seed = ")
                .and_then(|s| integer(s.trim_ascii(), u64::MAX, "seed").ok())
            {
                seed = Some(s);
            }
        } else if at == 1 && line.starts_with(b"--fsm-config") {
            let text = std::str::from_utf8(line)
                .map_err(|_| fail(at, "the `--fsm-config` line is not UTF-8".into()))?;
            log.machine = Some(config_line(text).map_err(|why| fail(at, why))?);
        } else if line.starts_with(b"[")
            || line.starts_with(b"Obj ")
            || line.trim_ascii().is_empty()
        {
            // Other ARGoS messages, the analyzer's objective-function lines, blank lines.
        } else {
            return Err(fail(
                at,
                format!(
                    "unrecognised line `{}`: expected a trace line, `Score <score>` or an ARGoS \
                     `[...]` message",
                    show(&line[..line.len().min(60)])
                ),
            ));
        }
    }
    if let Some(o) = open.take() {
        log.runs.push(close(o).map_err(|(l, why)| fail(l, why))?);
    }
    if log.runs.is_empty() {
        return Err(ImportError {
            path: path.to_path_buf(),
            line: None,
            reason: "no run in this file: no `Score` line".into(),
        });
    }
    Ok(log)
}

/// A run checked against its machine, as the project's steps: one list per robot.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckedRun {
    pub score: f64,
    pub seed: Option<u64>,
    pub robots: Vec<Vec<Step>>,
}

impl Log {
    /// Checks every block against `machine` and converts it to steps (see [`steps`]).
    pub fn check(&self, machine: &Machine) -> Result<Vec<CheckedRun>, ImportError> {
        self.runs
            .iter()
            .map(|run| {
                let robots = run
                    .robots
                    .iter()
                    .map(|b| steps(b, machine))
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(|(line, reason)| ImportError {
                        path: self.path.clone(),
                        line: Some(line),
                        reason,
                    })?;
                Ok(CheckedRun {
                    score: run.score,
                    seed: run.seed,
                    robots,
                })
            })
            .collect()
    }
}

/// The observation a tick's conditions saw.
pub fn observation(tick: &Tick) -> Observation {
    Observation {
        ground: tick.ground,
        neighbours: tick.neighbours,
    }
}

/// The transition a step records for a move from `state` to `destination`: the lowest-index
/// transition leading there that can fire under `observation`, else the lowest leading there.
/// Imported firings name the destination only (the printed `--c` is the first true condition,
/// not necessarily the one taken); the likelihood sums over every transition to that
/// destination, so which one is recorded does not change an estimate.
pub fn recorded_transition(state: &State, destination: u8, observation: Observation) -> Option<u8> {
    let to = |t: &&pfsm_shared::Transition| t.destination == destination;
    let mut leading = state.transitions.iter().enumerate().filter(|(_, t)| to(t));
    let first = leading.clone().next().map(|(k, _)| k as u8);
    leading
        .find(|(_, t)| pfsm_shared::firing_probability(&t.condition, observation) > 0.0)
        .map(|(k, _)| k as u8)
        .or(first)
}

/// One block as the project's steps, checked against `machine`. AutoMoDe prints the state
/// *after* each tick's transition; a step holds the state the tick was evaluated in, so step t's
/// state is line t−1's (state 0 for t = 0) and the move to line t's state is step t's firing.
/// Errors carry the line and the reason.
pub fn steps(block: &Block, machine: &Machine) -> Result<Vec<Step>, (u32, String)> {
    let mut out = Vec::with_capacity(block.ticks.len());
    let mut before: u8 = 0;
    let mut entering = true;
    for tick in &block.ticks {
        let line = tick.line;
        let Some(after) = machine.state(tick.state as usize) else {
            return Err((
                line,
                format!(
                    "state {} does not exist: the machine has {} states",
                    tick.state,
                    machine.len()
                ),
            ));
        };
        if after.behaviour.id() != tick.behaviour {
            return Err((
                line,
                format!(
                    "state {} is printed with behaviour {}, but the machine's state {} is {} ({})",
                    tick.state,
                    tick.behaviour,
                    tick.state,
                    after.behaviour.id(),
                    after.behaviour.name()
                ),
            ));
        }
        let state = &machine.states()[before as usize];
        let observation = observation(tick);
        let fired = match tick.firing {
            None if tick.state != before => {
                return Err((
                    line,
                    format!(
                        "the state changes from {before} to {} without a transition (`--c`)",
                        tick.state
                    ),
                ))
            }
            None => None,
            Some(_) if entering => {
                return Err((
                    line,
                    format!(
                        "a transition fires on the tick state {before} was entered, when AutoMoDe \
                         evaluates no condition"
                    ),
                ))
            }
            Some(c) => {
                if usize::from(c.index) >= state.transitions.len() {
                    return Err((
                        line,
                        format!(
                            "transition {} does not exist: state {before} has {} transitions",
                            c.index,
                            state.transitions.len()
                        ),
                    ));
                }
                let printed = state.transitions[usize::from(c.index)].destination;
                if c.true_conditions <= 1 && printed != tick.state {
                    return Err((
                        line,
                        format!(
                            "transition {} of state {before} leads to state {printed}, but the \
                             robot is in state {} after it",
                            c.index, tick.state
                        ),
                    ));
                }
                let Some(k) = recorded_transition(state, tick.state, observation) else {
                    return Err((
                        line,
                        format!(
                            "no transition of state {before} leads to state {}, where the robot \
                             is after this tick",
                            tick.state
                        ),
                    ));
                };
                let q = pfsm_shared::firing_probability(
                    &state.transitions[usize::from(k)].condition,
                    observation,
                );
                if q <= 0.0 {
                    return Err((
                        line,
                        format!(
                            "state {before} cannot reach state {} on {} floor with {} neighbours: \
                             its condition has probability 0 there",
                            tick.state,
                            tick.ground.name(),
                            tick.neighbours
                        ),
                    ));
                }
                Some(k)
            }
        };
        if fired.is_none() && !entering {
            let q1 = state
                .transitions
                .iter()
                .any(|t| pfsm_shared::firing_probability(&t.condition, observation) >= 1.0);
            if q1 {
                return Err((
                    line,
                    format!(
                        "state {before} stays although one of its conditions has probability 1 \
                         on {} floor with {} neighbours",
                        tick.ground.name(),
                        tick.neighbours
                    ),
                ));
            }
        }
        out.push(Step {
            state: before,
            entering,
            observation,
            fired,
        });
        entering = fired.is_some();
        before = tick.state;
    }
    debug_assert!(crate::episode::check_path(&out, machine).is_ok());
    Ok(out)
}

/// Share of a block's steps and firings per state, as the analyzer counts them: a tick counts
/// for the state printed on its line, a firing for the state it left.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Activity {
    pub ticks: Vec<u64>,
    pub firings: Vec<u64>,
}

impl Activity {
    /// Adds the runs of `log` (states beyond `states` are ignored: the check refuses them).
    pub fn add(&mut self, log: &Log, states: usize) {
        self.ticks.resize(states, 0);
        self.firings.resize(states, 0);
        for block in log.runs.iter().flat_map(|r| &r.robots) {
            let mut before = 0usize;
            for tick in &block.ticks {
                let s = tick.state as usize;
                if s < states {
                    self.ticks[s] += 1;
                }
                if tick.firing.is_some() && before < states {
                    self.firings[before] += 1;
                }
                before = s;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The quick reader accepts a line only where the general one reads it the same way.
    #[test]
    fn the_quick_reader_agrees_with_the_general_one() {
        let lines = [
            "--t 0 --s0 0 --n 0 --f 0.5 ",
            "--t 17 --s1 2 --c0 0 1 0.54 --a 1 --n 3 --f 0 ",
            "--t 4294967295 --s0 0 --n 0 --f 1",
            "--t 5 --s1 2 --c3 3 1 1e-3 --a 2 --n 255 --f 1   ",
            "--t 5 --s1 2 --c3 3 1 0.2 --n 2 --f 1 ",
            "--t 5  --s1 2 --n 2 --f 1 ",
            "--t 5 --s1 2 --n 256 --f 1 ",
            "--t 5 --s1 2 --c0 0 1 1.5 --a 1 --n 0 --f 1 ",
            "--t 5 --s1 2 --c0 0 0 0.5 --a 1 --n 0 --f 1 ",
            "--t 5 --s1 2 --c0 0 1 0.5 --a 0 --n 0 --f 1 ",
            "--t 5 --s1 2 --n 0 --f 0.50 ",
            "--t 5 --s1 2 --n 0 --f 0.3 ",
            "--t 5 --s1 2 --n 0 --f 1 x",
            "--t 99999999999 --s1 2 --n 0 --f 1 ",
        ];
        for text in lines {
            let general = trace_line(text.as_bytes(), 7);
            if let Some(quick) = quick_line(text.as_bytes(), 7) {
                assert_eq!(Ok(quick), general, "{text}");
            }
        }
        assert!(quick_line(lines[0].as_bytes(), 1).is_some());
        assert!(quick_line(lines[1].as_bytes(), 1).is_some());
        assert!(quick_line(lines[3].as_bytes(), 1).is_some());
    }
}
