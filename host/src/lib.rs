//! Library behind the `pfsm` binary: the binary parses arguments, this crate does the work.
//!
//! | module | what it holds |
//! |---|---|
//! | [`analyzer`] | the paper's analyzer script (Fed984/AutoMoDeFSMAnalysis), ported number for number |
//! | [`campaign`] | many swarm runs of given machines on the simulator, their dumps and scores |
//! | [`cli`] | the `pfsm` subcommands: argument parsing and printing (the only user of clap) |
//! | [`csv_text`] | CSV documents written with the csv crate, quoting what needs it |
//! | [`decoded`] | decoded trace records as typed rows (`pfsm decode`'s JSON lines) |
//! | [`design`] | automatic design by iterated F-Race on the simulator |
//! | [`dump`] | trace dumps on disk: reading, damage summaries, assembling run dumps |
//! | [`episode`] | per-robot episodes and run rewards from decoded dumps |
//! | [`estimator`] | the one estimator vocabulary: command-line names, reproduction columns, which likelihood each needs |
//! | [`estimate`] | every estimator of a modified machine's score: the paper's, per-step rewards, the world model, doubly robust, bootstrap intervals |
//! | [`fidelity`] | this simulator against ARGoS3: reference tables, Pearson's r, distances in ARGoS sds |
//! | [`import`] | AutoMoDe's own execution traces as the project's run dumps |
//! | [`improve`] | iterative improvement of a machine, screening its neighbours by estimate |
//! | [`manifest`] | `manifest.json`: a folder of run dumps' mission, machines and runs, as one typed document |
//! | `mcap_export` | a dump as an MCAP file for Foxglove (feature `mcap`, on by default) |
//! | [`ope`] | the generic off-policy evaluation core |
//! | [`report`] | figures (box plots, convergence, occupancy) drawn with plotters |
//! | [`reproduce`] | the paper's two experiments end to end |
//! | [`stats`] | Friedman, Nemenyi, two-sample tests, intervals, bootstrap, CSV tables |

pub mod analyzer;
pub mod campaign;
pub mod cli;
pub mod csv_text;
pub mod decoded;
pub mod design;
pub mod dump;
pub mod episode;
pub mod estimate;
pub mod estimator;
pub mod fidelity;
pub mod import;
pub mod improve;
pub mod manifest;
#[cfg(feature = "mcap")]
pub mod mcap_export;
pub mod ope;
pub mod report;
pub mod reproduce;
pub mod stats;
