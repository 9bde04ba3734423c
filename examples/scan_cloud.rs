//! Writes a scan-like cloud of an analytic surface ([`curvest::synthetic::scan`]) as an XYZ
//! file (`x y z` per line, no normals), for the speed measurement of issue 24 and for trying
//! the cloud path by hand.
//!
//! Run: `cargo run --release --example scan_cloud -- SURFACE POINTS NOISE OUTLIERS SEED OUT.xyz`
//! with `SURFACE` one of the names of [`curvest::synthetic::SurfaceKind`] (`torus`, ...),
//! `NOISE` the deviation in units of the dense region's spacing and `OUTLIERS` the fraction of
//! stray points. Prints the two spacings.

use std::io::Write as _;

use anyhow::{bail, Context, Result};
use curvest::synthetic::{scan_cloud, ScanOptions, SurfaceKind};

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [surface, points, noise, outliers, seed, out] = args.as_slice() else {
        bail!("usage: scan_cloud SURFACE POINTS NOISE OUTLIERS SEED OUT.xyz");
    };
    let kind: SurfaceKind = surface.parse()?;
    let options = ScanOptions {
        points: points.parse().context("POINTS")?,
        noise: noise.parse().context("NOISE")?,
        outliers: outliers.parse().context("OUTLIERS")?,
        seed: seed.parse().context("SEED")?,
    };
    let c = scan_cloud(kind.surface().as_ref(), &options)?;
    let mut f = std::io::BufWriter::new(std::fs::File::create(out).context("OUT")?);
    for p in &c.points {
        writeln!(f, "{} {} {}", p.x, p.y, p.z)?;
    }
    f.flush()?;
    println!(
        "{} points ({} on the surface); h_dense {:.6}, h_sparse {:.6}, noise sigma {:.6}",
        c.points.len(),
        c.surface_points,
        c.h_dense,
        c.h_sparse,
        options.noise * c.h_dense
    );
    Ok(())
}
