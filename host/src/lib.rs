//! Library behind the `pfsm` binary: the binary parses arguments, this crate does the work.

pub mod analyzer;
pub mod campaign;
pub mod cli;
pub mod design;
pub mod dump;
pub mod episode;
pub mod estimate;
pub mod import;
pub mod ope;
pub mod report;
pub mod reproduce;
pub mod stats;
