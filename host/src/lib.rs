//! Library behind the `pfsm` binary: the binary parses arguments, this crate does the work.

pub mod campaign;
pub mod cli;
pub mod csv_text;
pub mod decoded;
pub mod design;
pub mod dump;
pub mod episode;
pub mod estimate;
pub mod mcap_export;
pub mod ope;
pub mod report;
pub mod reproduce;
pub mod stats;
