//! One module per subcommand of `pfsm`: arguments and output; the work is in the library.

pub mod analyzer;
pub mod decode;
pub mod design;
pub mod estimate;
pub mod fidelity;
pub mod fsm;
pub mod import;
pub mod improve;
pub mod json;
pub mod mission;
pub mod ope;
pub mod prune;
pub mod reproduce;
pub mod run;
pub mod simulate;
pub mod stats;
pub mod values;

use std::error::Error;
use std::str::FromStr;

use clap::builder::{PossibleValuesParser, TypedValueParser};

/// A parser for a library value spelt as one of `names` (its [`FromStr`] names): `--help` lists
/// them, and clap reports any other string with the list.
pub(crate) fn named<T>(names: &'static [&'static str]) -> impl TypedValueParser<Value = T>
where
    T: FromStr + Clone + Send + Sync + 'static,
    T::Err: Into<Box<dyn Error + Send + Sync + 'static>>,
{
    PossibleValuesParser::new(names.iter().copied()).try_map(|s: String| s.parse::<T>())
}
