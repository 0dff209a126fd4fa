//! Importing AutoMoDe's text traces: parsing and checking the ten canonical ARGoS runs
//! (`data/automode-traces/`, decompressed once before timing) against their machine. Target:
//! ≥ 50 MB/s of trace text on one core. Gzip decompression and writing the dumps are timed
//! apart: they are not the importer's own work.
//!
//! Run with `cargo bench -p pfsm-host --bench import`.

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use pfsm_host::import::automode;

const CANONICAL: &str = "--nstates 2 --s0 0 --rwm0 5 --n0 1 --n0x0 0 --c0x0 0 --p0x0 0.54 --s1 2 --n1 1 --n1x0 0 --c1x0 2 --p1x0 0.12";

/// Runs `f` repeatedly for about a second; the fastest run's time.
fn fastest(mut f: impl FnMut()) -> Duration {
    let mut best = Duration::MAX;
    let start = Instant::now();
    let mut runs = 0;
    while runs < 5 || start.elapsed() < Duration::from_secs(1) {
        let t = Instant::now();
        f();
        best = best.min(t.elapsed());
        runs += 1;
    }
    best
}

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/automode-traces");
    let files: Vec<PathBuf> = (1..=10)
        .map(|s| dir.join(format!("canonical_seed{s}.txt.gz")))
        .collect();
    let compressed: Vec<Vec<u8>> = files.iter().map(|f| std::fs::read(f).unwrap()).collect();
    let texts: Vec<Vec<u8>> = compressed
        .iter()
        .map(|c| automode::decompress(c).unwrap())
        .collect();
    let bytes: usize = texts.iter().map(Vec::len).sum();
    let machine = pfsm_shared::parse(CANONICAL).unwrap();

    let parse = fastest(|| {
        for (path, text) in files.iter().zip(&texts) {
            black_box(automode::parse(path, black_box(text)).unwrap());
        }
    });
    let logs: Vec<automode::Log> = files
        .iter()
        .zip(&texts)
        .map(|(p, t)| automode::parse(p, t).unwrap())
        .collect();
    let check = fastest(|| {
        for log in &logs {
            black_box(log.check(&machine).unwrap());
        }
    });
    let both = fastest(|| {
        for (path, text) in files.iter().zip(&texts) {
            let log = automode::parse(path, black_box(text)).unwrap();
            black_box(log.check(&machine).unwrap());
        }
    });
    let gunzip = fastest(|| {
        for c in &compressed {
            black_box(automode::decompress(black_box(c)).unwrap());
        }
    });
    let mb = bytes as f64 / 1e6;
    let rate = |d: Duration| mb / d.as_secs_f64();
    println!(
        "trace text: {mb:.2} MB in {} files, {} lines",
        files.len(),
        texts
            .iter()
            .map(|t| t.iter().filter(|&&b| b == b'\n').count())
            .sum::<usize>()
    );
    println!(
        "parse               {:>8.2} ms  {:>7.1} MB/s",
        parse.as_secs_f64() * 1e3,
        rate(parse)
    );
    println!(
        "check               {:>8.2} ms  {:>7.1} MB/s",
        check.as_secs_f64() * 1e3,
        rate(check)
    );
    println!(
        "parse + check       {:>8.2} ms  {:>7.1} MB/s  (target ≥ 50 MB/s)",
        both.as_secs_f64() * 1e3,
        rate(both)
    );
    println!(
        "gunzip (apart)      {:>8.2} ms  {:>7.1} MB/s of text",
        gunzip.as_secs_f64() * 1e3,
        rate(gunzip)
    );
}
