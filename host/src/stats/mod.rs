//! Statistics for comparing machines and estimators: Friedman's test with Nemenyi's critical
//! difference, two-sample tests, Student t and bootstrap intervals; the distributions behind their
//! p-values come from statrs (`special` adds the studentized range it lacks).

pub mod bootstrap;
pub mod correlation;
pub mod friedman;
pub mod interval;
pub mod quantile;
pub(crate) mod rank;
pub mod special;
pub mod table;
pub mod two_sample;

pub use bootstrap::{bootstrap, bootstrap_many, Bootstrap, BootstrapError, BootstrapIntervals};
pub use correlation::spearman;
pub use friedman::{
    friedman, nemenyi_critical_difference, nemenyi_q, FTest, Friedman, FriedmanError,
    FriedmanReport, NemenyiReport,
};
pub use interval::{student_t, Interval, IntervalError};
pub use quantile::quantile;
pub use table::{read_table, Table, TableError};
pub use two_sample::{mann_whitney, welch, MannWhitney, TwoSampleError, Welch};
