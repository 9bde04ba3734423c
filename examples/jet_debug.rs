//! Jet normals on one scan-like cloud (5,000 points, seed 1): time, the distribution of the
//! chosen neighbourhood sizes, the outlier count and the angle to the true normals (RMS, p50,
//! p99, degrees). The measurement behind the defaults of [`curvest::cloud::JetOptions`].
//!
//! Run: `cargo run --release --example jet_debug -- [SURFACE NOISE GAMMA LADDER]`, by default
//! `sphere 0.25 4 20,35,60,100` (`NOISE` in units of the dense region's spacing); a few seconds.

use anyhow::{bail, Context, Result};
use curvest::cloud::{jet_normals, JetOptions, KdTree};
use curvest::synthetic::{scan_cloud, ScanOptions, SurfaceKind};

fn main() -> Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let a: Vec<&str> = match a.len() {
        0 => vec!["sphere", "0.25", "4", "20,35,60,100"],
        4 => a.iter().map(String::as_str).collect(),
        _ => bail!("usage: jet_debug [SURFACE NOISE GAMMA LADDER]"),
    };
    let kind: SurfaceKind = a[0].parse().context("SURFACE")?;
    let noise: f64 = a[1].parse().context("NOISE: a number")?;
    let gamma: f64 = a[2].parse().context("GAMMA: a number")?;
    let c = scan_cloud(
        kind.surface().as_ref(),
        &ScanOptions {
            points: 5000,
            noise,
            outliers: 0.0,
            seed: 1,
        },
    )?;
    let tree = KdTree::new(&c.points)?;
    let lad = a[3]
        .split(',')
        .map(|x| x.parse::<usize>())
        .collect::<std::result::Result<Vec<_>, _>>()
        .context("LADDER: comma-separated sizes")?;
    let o = JetOptions::default().with_gamma(gamma)?.with_ladder(lad)?;
    let t = std::time::Instant::now();
    let j = jet_normals(&c.points, &tree, &o)?;
    let el = t.elapsed().as_secs_f64();
    let mut hist = std::collections::BTreeMap::new();
    let mut ang = vec![];
    let mut out = 0;
    for (i, x) in j.iter().enumerate() {
        *hist.entry(x.k).or_insert(0) += 1;
        if x.outlier {
            out += 1;
            continue;
        }
        ang.push(
            x.normal
                .dot(&c.normals[i])
                .abs()
                .min(1.0)
                .acos()
                .to_degrees(),
        );
    }
    ang.sort_by(f64::total_cmp);
    let rms = (ang.iter().map(|a| a * a).sum::<f64>() / ang.len() as f64).sqrt();
    println!(
        "{el:.2}s k {:?} outliers {out} angle rms {rms:.3} p50 {:.3} p99 {:.3}",
        hist,
        ang[ang.len() / 2],
        ang[ang.len() * 99 / 100]
    );
    Ok(())
}
