//! `pfsm stats`: statistical tests on tables of scores.

use std::fs::File;
use std::io::{BufReader, Write};
use std::path::PathBuf;

use crate::stats::{friedman, nemenyi_critical_difference, read_table, FriedmanReport};
use anyhow::{Context, Result};

/// Statistical tests on tables of scores.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub test: Test,
}

#[derive(Debug, clap::Subcommand)]
pub enum Test {
    /// Friedman rank-sum test with Iman–Davenport F and Nemenyi critical difference.
    ///
    /// FILE is CSV: a header row of treatment names, then one row per block (e.g. one row per
    /// machine, one column per estimator).
    Friedman(FriedmanArgs),
}

#[derive(Debug, clap::Args)]
pub struct FriedmanArgs {
    /// CSV table: header of treatment names, one row of numbers per block.
    pub file: PathBuf,
    /// Significance level of the Nemenyi critical difference.
    #[arg(long, default_value_t = 0.05)]
    pub alpha: f64,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

pub fn run(args: Args) -> Result<()> {
    match args.test {
        Test::Friedman(args) => run_friedman(args),
    }
}

fn run_friedman(args: FriedmanArgs) -> Result<()> {
    if !(args.alpha > 0.0 && args.alpha < 1.0) {
        anyhow::bail!("--alpha {} is not between 0 and 1", args.alpha);
    }
    let reader =
        File::open(&args.file).with_context(|| format!("cannot open {}", args.file.display()))?;
    let table =
        read_table(BufReader::new(reader)).with_context(|| format!("{}", args.file.display()))?;
    let test = friedman(&table.rows).with_context(|| format!("{}", args.file.display()))?;
    let cd = nemenyi_critical_difference(test.treatments, test.blocks, args.alpha);
    let mut out = std::io::stdout().lock();
    if args.json {
        let report = FriedmanReport::new(&test, &table.columns, args.alpha);
        let report = serde_json::to_string(&report)?;
        writeln!(out, "{report}")?;
        return Ok(());
    }
    writeln!(
        out,
        "Friedman rank-sum test: {} blocks, {} treatments",
        test.blocks, test.treatments
    )?;
    writeln!(
        out,
        "chi-squared      {:.6} (tie-corrected), df {}, p {:.6e}",
        test.chi_squared, test.df, test.p_value
    )?;
    match test.iman_davenport {
        Some(f) => writeln!(
            out,
            "Iman-Davenport   F {:.6}, df {} and {}, p {:.6e}",
            f.f, f.df1, f.df2, f.p_value
        )?,
        None => writeln!(
            out,
            "Iman-Davenport   F undefined: every block ranks the treatments the same way (p = 0)"
        )?,
    }
    writeln!(out, "mean ranks (1 = smallest):")?;
    let width = table
        .columns
        .iter()
        .map(|c| c.chars().count())
        .max()
        .unwrap_or(0);
    for (name, rank) in table.columns.iter().zip(&test.mean_ranks) {
        writeln!(out, "  {name:<width$}  {rank:.4}")?;
    }
    if let Some(cd) = cd {
        writeln!(
            out,
            "Nemenyi critical difference (alpha {}): {cd:.4}",
            args.alpha
        )?;
    }
    Ok(())
}
