//! One module per subcommand of `pfsm`: arguments and output; the work is in the library.

pub mod analyzer;
pub mod decode;
pub mod design;
pub mod estimate;
pub mod fsm;
pub mod import;
pub mod improve;
pub mod ope;
pub mod prune;
pub mod reproduce;
pub mod run;
pub mod simulate;
pub mod stats;
pub mod values;
