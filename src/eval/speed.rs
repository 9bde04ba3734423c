//! The speed bench (`curvest bench speed`, issue 28): the whole `estimate` process per method
//! and mesh size, split into its stages, with its peak memory.
//!
//! The inputs ([`SpeedShape`]) are a regular torus ([`speed_torus`]), the same torus with
//! Gaussian noise, and that noisy torus's vertices as a point cloud without normals, each
//! written as binary PLY; each (input, method, size) runs in a child process of its own (the CLI's hidden `bench speed-run`, the `estimate`
//! pipeline with a clock around each stage), which prints one [`SpeedRun`] line. A child per
//! run is what makes the peak memory a figure of the run: the kernel's high-water mark of the
//! resident set (`VmHWM` in `/proc/self/status`, [`peak_rss_kib`]) only grows over a process's
//! life, so runs in one process would report the largest so far. The child reads it after
//! every stage, so the line also says which stage sets the peak.
//!
//! The stages, in order ([`STAGES`]): `read` (parse the file), `orient` (the topology and the
//! coherent orientation, DESIGN.md §2), `normals` (the mesh's derived data: topology, vertex
//! normals, face and corner areas), `estimate` (the estimator, which gathers every vertex's
//! support region itself, and the status flags) and `write` (the CSV). A cloud has no
//! `orient` stage (its normals are oriented where they are computed), and its `normals` stage
//! is the jet normals with their orientation.

use crate::synthetic::{displace, regular_grid, NoiseDirection, SyntheticMesh, Torus};
use crate::Result;
use std::fmt::Write as _;

/// The stages of one run, in order.
pub const STAGES: [&str; 5] = ["read", "orient", "normals", "estimate", "write"];

/// The regular torus (ring radius 2, tube radius 1) on a `2n x n` grid whose `4 n^2` faces are
/// the nearest to `faces` (`n >= 3`).
pub fn speed_torus(faces: usize) -> Result<SyntheticMesh> {
    let n = ((faces as f64 / 4.0).sqrt().round() as usize).max(3);
    regular_grid(&Torus::default(), 2 * n, n)
}

/// The noise of [`SpeedShape::NoisyTorus`] and [`SpeedShape::Cloud`]: Gaussian, of deviation
/// 1% of the torus's median edge per axis (the accuracy bench's 1% level), seed 1.
pub const SPEED_NOISE: f64 = 0.01;

/// An input of the speed bench.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpeedShape {
    /// The regular torus of [`speed_torus`], clean: the one-ring fit's and the fixed support's
    /// best case.
    Torus,
    /// The same torus with [`SPEED_NOISE`]: the adaptive support's ladder and its pooled-bias
    /// pass do their full work on a noisy mesh.
    NoisyTorus,
    /// The noisy torus's vertices as a point cloud without normals: the cloud path, with the
    /// jet normals and the kd-tree supports. Its size is the number of points.
    Cloud,
}

impl SpeedShape {
    /// Every shape, in the table's order.
    pub const ALL: [SpeedShape; 3] = [SpeedShape::Torus, SpeedShape::NoisyTorus, SpeedShape::Cloud];

    /// The name on the command line and in the table: `torus`, `noisy-torus`, `cloud`.
    pub fn name(self) -> &'static str {
        match self {
            SpeedShape::Torus => "torus",
            SpeedShape::NoisyTorus => "noisy-torus",
            SpeedShape::Cloud => "cloud",
        }
    }

    /// The shape of a name ([`SpeedShape::name`]).
    pub fn from_name(name: &str) -> Option<SpeedShape> {
        SpeedShape::ALL.into_iter().find(|s| s.name() == name)
    }

    /// Whether the input is a point cloud.
    pub fn is_cloud(self) -> bool {
        self == SpeedShape::Cloud
    }

    /// The input of this shape for `size` (faces for the meshes, points for the cloud: the
    /// noisy torus of `2 size` faces, which has `size` vertices). A cloud's mesh has no faces.
    ///
    /// # Errors
    /// Those of the torus's generation and of the noise.
    pub fn build(self, size: usize) -> Result<SyntheticMesh> {
        let faces = if self.is_cloud() { 2 * size } else { size };
        let mut m = speed_torus(faces)?;
        if self != SpeedShape::Torus {
            let sigma = SPEED_NOISE * m.mesh.median_edge_length();
            let normals = m.normals.clone();
            displace(
                &mut m.mesh.positions,
                &normals,
                sigma,
                NoiseDirection::Full,
                1,
            )?;
        }
        if self.is_cloud() {
            m.mesh.triangles.clear();
        }
        Ok(m)
    }
}

/// The resident set's high-water mark of this process in KiB (`VmHWM` of `/proc/self/status`),
/// `None` where that file or line does not exist (not Linux).
pub fn peak_rss_kib() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    s.lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|rest| rest.trim().strip_suffix("kB"))
        .and_then(|n| n.trim().parse().ok())
}

/// What one child run reports: wall seconds per stage ([`STAGES`]) and the peak resident set
/// after each stage (KiB; 0 where unknown).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SpeedRun {
    /// Wall seconds of each stage.
    pub seconds: [f64; 5],
    /// `VmHWM` after each stage, KiB.
    pub peak_kib: [u64; 5],
}

/// The prefix of a [`SpeedRun`] line.
const RUN_PREFIX: &str = "speed-run";

impl SpeedRun {
    /// The whole run's wall time, the sum of the stages.
    pub fn total(&self) -> f64 {
        self.seconds.iter().sum()
    }

    /// The peak resident set of the run (KiB), the last stage's high-water mark.
    pub fn peak(&self) -> u64 {
        self.peak_kib.iter().copied().max().unwrap_or(0)
    }

    /// The one-line form the child prints:
    /// `speed-run read=S:KIB orient=S:KIB normals=S:KIB estimate=S:KIB write=S:KIB`.
    pub fn to_line(&self) -> String {
        let mut s = RUN_PREFIX.to_string();
        for (k, name) in STAGES.iter().enumerate() {
            let _ = write!(s, " {name}={}:{}", self.seconds[k], self.peak_kib[k]);
        }
        s
    }

    /// Parses [`SpeedRun::to_line`]'s form out of a child's output (the first line that starts
    /// with `speed-run`); `None` when there is none or it is malformed.
    pub fn from_output(text: &str) -> Option<SpeedRun> {
        let line = text.lines().find(|l| l.starts_with(RUN_PREFIX))?;
        let mut run = SpeedRun::default();
        let mut fields = line[RUN_PREFIX.len()..].split_whitespace();
        for (k, name) in STAGES.iter().enumerate() {
            let (key, value) = fields.next()?.split_once('=')?;
            if key != *name {
                return None;
            }
            let (t, kib) = value.split_once(':')?;
            run.seconds[k] = t
                .parse()
                .ok()
                .filter(|t: &f64| t.is_finite() && *t >= 0.0)?;
            run.peak_kib[k] = kib.parse().ok()?;
        }
        fields.next().is_none().then_some(run)
    }
}

/// One row of the speed table: a method on an input.
#[derive(Clone, Debug, PartialEq)]
pub struct SpeedRecord {
    /// The input's shape.
    pub shape: SpeedShape,
    /// The method as given to the bench (`one-ring`, `m-estimation+fixed`, ...).
    pub method: String,
    /// Faces of the mesh; for a cloud, its points (the size the throughput counts).
    pub faces: usize,
    /// Vertices of the mesh or points of the cloud (rows of the output).
    pub vertices: usize,
    /// The child's report.
    pub run: SpeedRun,
    /// Wall seconds of the whole child process, from its start to its exit as the parent
    /// sees them (the stages plus the process's start, argument parsing and exit).
    pub process_seconds: f64,
}

/// The speed table in markdown: per (input, size, method) the stage times, their sum, the
/// whole process's time, the throughput (faces, or a cloud's points, per second of the whole
/// process, and microseconds per vertex or point) and the peak resident set (MB of 10^6
/// bytes, and per million faces or points); then, per input and size, the ratio of every
/// method's process time to every earlier method's (`B / A` for `A` listed before `B`).
pub fn speed_table(records: &[SpeedRecord]) -> String {
    let mut s = String::new();
    s.push_str("| input | size | method |");
    for name in STAGES {
        let _ = write!(s, " {name} s |");
    }
    s.push_str(
        " stages s | process s | size/s | us/vertex | peak MB | MB per 1M |\n|---|---:|---|",
    );
    s.push_str(&"---:|".repeat(STAGES.len() + 6));
    s.push('\n');
    for r in records {
        let total = r.run.total();
        let mb = r.run.peak() as f64 * 1024.0 / 1e6;
        let _ = write!(s, "| {} | {} | {} |", r.shape.name(), r.faces, r.method);
        for t in r.run.seconds {
            let _ = write!(s, " {t:.3} |");
        }
        let process = r.process_seconds;
        let _ = writeln!(
            s,
            " {total:.3} | {process:.3} | {:.3e} | {:.2} | {mb:.0} | {:.0} |",
            r.faces as f64 / process.max(1e-12),
            1e6 * process / r.vertices.max(1) as f64,
            mb * 1e6 / r.faces.max(1) as f64,
        );
    }
    let mut inputs: Vec<(SpeedShape, usize)> = records.iter().map(|r| (r.shape, r.faces)).collect();
    inputs.dedup();
    let mut ratios = String::new();
    for &(shape, faces) in &inputs {
        let at: Vec<&SpeedRecord> = records
            .iter()
            .filter(|r| r.shape == shape && r.faces == faces)
            .collect();
        for (j, b) in at.iter().enumerate() {
            for a in &at[..j] {
                let _ = writeln!(
                    ratios,
                    "| {} | {faces} | {} / {} | {:.2} |",
                    shape.name(),
                    b.method,
                    a.method,
                    b.process_seconds / a.process_seconds.max(1e-12)
                );
            }
        }
    }
    if !ratios.is_empty() {
        s.push_str("\n| input | size | ratio of process times | value |\n|---|---:|---|---:|\n");
        s.push_str(&ratios);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_lines_round_trip_and_reject_malformed_ones() {
        let run = SpeedRun {
            seconds: [0.25, 0.125, 1.5, 10.0, 0.5],
            peak_kib: [1000, 2000, 3000, 4000, 4100],
        };
        let text = format!("noise\n{}\n", run.to_line());
        assert_eq!(SpeedRun::from_output(&text), Some(run.clone()));
        assert_eq!(run.total(), 12.375);
        assert_eq!(run.peak(), 4100);
        let line = run.to_line();
        for bad in [
            line.replace("orient=", "orientation="),
            line.replace("=0.125:", "=nan:"),
            format!("{line} extra=1:2"),
            line.rsplit_once(' ').unwrap().0.to_string(),
        ] {
            assert_eq!(SpeedRun::from_output(&bad), None, "{bad}");
        }
    }

    #[test]
    fn table_has_a_row_per_record_and_the_ratios_per_size() {
        let rec = |method: &str, faces, total: f64| SpeedRecord {
            shape: SpeedShape::Torus,
            method: method.into(),
            faces,
            vertices: faces / 2,
            run: SpeedRun {
                seconds: [0.0, 0.0, 0.0, total, 0.0],
                peak_kib: [0, 0, 0, 0, 15_625],
            },
            process_seconds: total + 0.5,
        };
        let t = speed_table(&[
            rec("one-ring", 1000, 1.5),
            rec("m-estimation", 1000, 5.5),
            rec("one-ring", 4000, 2.0),
        ]);
        assert!(
            t.contains("| torus | 1000 | m-estimation / one-ring | 3.00 |"),
            "{t}"
        );
        assert_eq!(t.matches("ratio").count(), 1);
        assert_eq!(
            t.lines()
                .filter(|l| l.starts_with("| torus | 4000 |"))
                .count(),
            1
        );
        // 15,625 KiB = 16 MB on 1,000 faces, 16,000 MB per million faces
        assert!(t.contains("| 16 | 16000 |"), "{t}");
    }

    #[test]
    fn torus_sizes_are_the_nearest_grids() {
        let m = speed_torus(10_000).unwrap();
        assert_eq!(m.mesh.face_count(), 10_000);
        assert_eq!(m.mesh.vertex_count(), 5_000);
        assert_eq!(speed_torus(0).unwrap().mesh.face_count(), 36);
    }

    /// The noisy shapes move every vertex by about the noise (three axes of 1% of the median
    /// edge each: a mean distance of `sqrt(8 / pi) 0.01 L = 0.016 L`), the cloud has the noisy
    /// torus's vertices and no faces.
    #[test]
    fn the_shapes_are_the_torus_with_and_without_noise_and_faces() {
        let clean = SpeedShape::Torus.build(10_000).unwrap();
        let noisy = SpeedShape::NoisyTorus.build(10_000).unwrap();
        let cloud = SpeedShape::Cloud.build(5_000).unwrap();
        let l = clean.mesh.median_edge_length();
        let d: Vec<f64> = clean
            .mesh
            .positions
            .iter()
            .zip(&noisy.mesh.positions)
            .map(|(a, b)| (a - b).norm() / l)
            .collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let expected = (8.0 / std::f64::consts::PI).sqrt() * SPEED_NOISE;
        // 5,000 samples of a chi distribution: the mean within 5% of its value.
        assert!(
            (mean / expected - 1.0).abs() < 0.05,
            "{mean} against {expected}"
        );
        assert_eq!(noisy.mesh.triangles, clean.mesh.triangles);
        assert_eq!(cloud.mesh.positions, noisy.mesh.positions);
        assert!(cloud.mesh.triangles.is_empty());
        for shape in SpeedShape::ALL {
            assert_eq!(SpeedShape::from_name(shape.name()), Some(shape));
        }
        assert_eq!(SpeedShape::from_name("sphere"), None);
    }

    #[test]
    fn peak_rss_is_read_on_linux() {
        if std::path::Path::new("/proc/self/status").exists() {
            assert!(peak_rss_kib().unwrap() > 0);
        }
    }
}
