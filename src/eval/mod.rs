//! The accuracy bench (issue 5; DESIGN.md §5; thesis ch. 6): the six analytic surfaces of
//! [`crate::synthetic`], every method on the same meshes with the same normals, errors against
//! the analytic values, aggregated over seeds, written as CSV, a markdown summary and plots.
//!
//! * [`metrics`]: per (mesh, method) errors ([`MeshMetrics`]: RMS of `k1`, `k2`, `H`, `K`, the
//!   angular error of `d1`, quantiles of `|dH|`, unestimated counts);
//! * [`config`]: the suites and their levels ([`BenchConfig`]), parsed from the CLI's strings;
//! * [`runner`]: [`run`] builds the meshes and runs the methods;
//! * [`results`], [`report`], [`plot`]: aggregation over seeds, CSV, markdown, SVG/PNG plots;
//! * [`Oracle`]: an estimator that returns the analytic values (a test of the bench);
//! * [`peers`]: the bench's meshes written out for other tools, and their values read back as
//!   methods;
//! * [`sheets`]: comparison sheets, pictures of every method against noise levels per surface;
//! * [`calibration`]: the coverage of the robust fit's standard errors
//!   (`curvest bench calibration`, docs/uncertainty.md);
//! * [`cli`]: [`cli::bench_accuracy`], the whole `curvest bench accuracy` command but the
//!   argument parser, the method registry and the progress bar;
//! * [`stability`]: the self-consistency of a method under a small perturbation of a mesh
//!   (`curvest bench stability`, docs/robustness.md);
//! * [`speed`]: the speed bench's meshes, its child runs' report and its table (`curvest bench
//!   speed`, docs/performance.md).
//!
//! The protocol and its differences from the thesis are described in docs/accuracy-bench.md.

pub mod calibration;
pub mod cli;
pub mod clouds;
pub mod config;
pub mod metrics;
mod oracle;
pub mod peers;
pub mod plot;
pub mod report;
pub mod results;
pub mod runner;
pub mod sheets;
pub mod speed;
pub mod stability;
pub mod suites;

pub use config::{parse_method_list, parse_suites, BenchConfig, MethodList, SuiteKind};
pub use metrics::{
    axis_angle_deg, mesh_metrics, mesh_metrics_with, quantile_sorted, MeshMetrics, Metric,
    MetricsScratch, DIRECTION_GAP,
};
pub use oracle::Oracle;
pub use report::{markdown_summary, write_all, WrittenFiles};
pub use results::{BenchResults, Condition, Record, Summary};
pub use runner::{evaluate_mesh, run, run_plans, MethodOutcome};
pub use suites::{
    bench_mesh, clean_mesh, plans, tessellation_is_seeded, BenchMesh, Plan, DECIMATED,
};
