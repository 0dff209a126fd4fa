//! `pfsm decode DUMP`: a dump's records as JSON lines, CSV or an MCAP file, its damage on stderr.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

use crate::decoded::{device_name, fault_name, DecodedRecord};
use crate::dump;
use anyhow::{bail, Context, Result};
use clap::{Args as ClapArgs, ValueEnum};
use pfsm_shared::trace::{Decoder, Record};

#[derive(Debug, ClapArgs)]
pub struct Args {
    /// The dump file (one robot's frames, or a whole run).
    pub dump: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Jsonl)]
    pub format: Format,
    /// Write to FILE instead of standard output (required for `--format mcap`).
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Exit with status 1 if the dump is damaged.
    #[arg(long)]
    pub strict: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// One JSON object per record.
    Jsonl,
    /// One CSV row per record: kind,robot,index,state,entering,ground,neighbours,fired,detail.
    Csv,
    /// An MCAP file for Foxglove: a channel per robot, a message per step (needs `-o FILE`).
    Mcap,
}

/// Columns of `--format csv`.
const CSV_COLUMNS: [&str; 9] = [
    "kind",
    "robot",
    "index",
    "state",
    "entering",
    "ground",
    "neighbours",
    "fired",
    "detail",
];

pub fn run(args: Args) -> Result<i32> {
    let bytes = dump::read(&args.dump)?;
    let mut decoder = Decoder::new(&bytes);
    match (args.format, &args.output) {
        (Format::Mcap, None) => bail!(
            "--format mcap writes a binary file: name it with -o FILE (e.g. -o {}.mcap)",
            args.dump.with_extension("").display()
        ),
        #[cfg(not(feature = "mcap"))]
        (Format::Mcap, Some(_)) => {
            bail!("this pfsm was built without the `mcap` feature: rebuild with default features")
        }
        #[cfg(feature = "mcap")]
        (Format::Mcap, Some(path)) => {
            let file =
                File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
            let mut out = BufWriter::new(file);
            crate::mcap_export::write_mcap(&mut decoder, &mut out)
                .with_context(|| format!("cannot write {}", path.display()))?;
            out.flush()
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        (format, Some(path)) => {
            let file =
                File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
            write_text(format, &mut decoder, BufWriter::new(file))
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        (format, None) => {
            let stdout = std::io::stdout();
            write_text(format, &mut decoder, BufWriter::new(stdout.lock()))?;
        }
    }
    let report = decoder.report();
    eprintln!(
        "{}: {} bytes, {} frames{}",
        args.dump.display(),
        report.bytes,
        report.frames,
        match dump::damage_summary(report) {
            Some(s) => format!("; damaged: {s}"),
            None => ", no damage".to_owned(),
        }
    );
    Ok(if args.strict && !report.is_clean() {
        1
    } else {
        0
    })
}

/// The records as JSON lines or CSV rows.
fn write_text(
    format: Format,
    records: impl Iterator<Item = Record>,
    mut out: impl Write,
) -> Result<()> {
    if format == Format::Csv {
        let mut csv = csv::Writer::from_writer(out);
        csv.write_record(CSV_COLUMNS)?;
        for record in records {
            csv.write_record(record_csv(&record))?;
        }
        csv.flush()?;
        return Ok(());
    }
    for record in records {
        serde_json::to_writer(&mut out, &DecodedRecord::from(&record))?;
        out.write_all(b"\n")?;
    }
    out.flush()?;
    Ok(())
}

/// The CSV row of a record (see [`CSV_COLUMNS`]); the csv writer quotes fields as needed.
fn record_csv(record: &Record) -> [String; 9] {
    let text = |s: &str| s.to_owned();
    let blank = String::new;
    match record {
        Record::Header(h) => [
            text("header"),
            h.robot.to_string(),
            blank(),
            blank(),
            blank(),
            blank(),
            blank(),
            blank(),
            format!(
                "run={} seed={} period_ms={} version={} machine={}",
                h.run, h.seed, h.control_period_ms, h.version, h.machine
            ),
        ],
        Record::Step { robot, index, step } => [
            text("step"),
            robot.to_string(),
            index.to_string(),
            step.state.to_string(),
            (step.entering as u8).to_string(),
            text(step.observation.ground.name()),
            step.observation.neighbours.to_string(),
            step.fired.map(|f| f.to_string()).unwrap_or_default(),
            blank(),
        ],
        Record::Fault { robot, fault } => [
            text("fault"),
            robot.to_string(),
            fault.step.to_string(),
            blank(),
            blank(),
            blank(),
            blank(),
            blank(),
            format!("{} {}", device_name(fault.device), fault_name(fault.kind)),
        ],
        Record::Overflow { robot, overflow } => [
            text("overflow"),
            robot.to_string(),
            overflow.step.to_string(),
            blank(),
            blank(),
            blank(),
            blank(),
            blank(),
            format!("dropped={}", overflow.dropped),
        ],
        Record::End { robot, end } => [
            text("end"),
            robot.to_string(),
            end.steps.to_string(),
            blank(),
            blank(),
            blank(),
            blank(),
            blank(),
            blank(),
        ],
        Record::Run(r) => [
            text("run"),
            blank(),
            blank(),
            blank(),
            blank(),
            blank(),
            blank(),
            blank(),
            format!(
                "run={} score={} robots={} steps={}",
                r.run, r.score, r.robots, r.steps
            ),
        ],
        Record::Mission(m) => [
            text("mission"),
            blank(),
            blank(),
            blank(),
            blank(),
            blank(),
            blank(),
            blank(),
            crate::decoded::mission_settings(m),
        ],
    }
}
