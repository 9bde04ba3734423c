//! Normals of point clouds from a robustly fitted osculating jet over each point's nearest
//! neighbours in a kd-tree ([`crate::geometry::point_jet`] holds the fit); points far off their
//! fitted surface are flagged as outliers.
//!
//! The method is described in the [`cloud`](crate::cloud#jet-normals) module documentation.

use rayon::prelude::*;

use super::kdtree::{self_first, KdTree};
use crate::error::{Error, Result};
use crate::geometry::point_jet::{fit_row, is_outlier, JetNormal, JetOptions, Scratch};
use crate::geometry::{Point3, Vec3};
use crate::robust::scale::median_in_place;

/// Jet normals (unoriented) and outlier flags of the points of `tree` (`points[i]` is its
/// point `i`). Each point queries its own `options.max_k()` nearest points (no table of that
/// size is held, so memory stays at one row per thread). Parallel, gathering: each point's
/// result depends only on its own neighbours, so the output is the same for any thread count.
///
/// # Errors
/// [`Error::InvalidParameter`] for invalid options, a point count that differs from the
/// tree's, or a cloud smaller than the ladder's smallest size (larger sizes than the cloud
/// has points are left out).
pub fn jet_normals(
    points: &[Point3],
    tree: &KdTree,
    options: &JetOptions,
) -> Result<Vec<JetNormal>> {
    options.validate()?;
    if tree.len() != points.len() {
        return Err(Error::InvalidParameter {
            name: "points",
            reason: format!("{} points, the tree has {}", points.len(), tree.len()),
        });
    }
    // Sizes above the cloud's size are dropped (a small cloud fits what it has).
    let Some(options) = options.within(points.len()) else {
        return Err(Error::InvalidParameter {
            name: "jet ladder",
            reason: format!(
                "its smallest neighbourhood has {} points, the cloud {}",
                options.ladder[0],
                points.len()
            ),
        });
    };
    let options = &options;
    let kmax = options.max_k();
    let mut out = (0..points.len())
        .into_par_iter()
        .map_init(Scratch::default, |s, i| {
            tree.k_nearest_into(&points[i], kmax, &mut s.hits);
            self_first(i as u32, &mut s.hits, kmax);
            s.row.clear();
            s.row.extend(s.hits.iter().map(|h| h.0));
            let row = std::mem::take(&mut s.row);
            let r = fit_row(points, &row, options, s);
            s.row = row;
            r
        })
        .collect::<Vec<_>>();
    if options.outlier_threshold.is_infinite() {
        return Ok(out);
    }
    // The outlier test, against the median start scale of the smallest neighbourhood. It
    // queries the 20 nearest again: keeping the first query's would hold 80 bytes a point for
    // a query that costs about 2% of the jets.
    let k0 = options.ladder[0];
    let flags: Vec<bool> = (0..points.len())
        .into_par_iter()
        .map_init(
            || (Vec::new(), Vec::new()),
            |(hits, scales): &mut (Vec<(u32, f64)>, Vec<f64>), i| {
                tree.k_nearest_into(&points[i], k0, hits);
                scales.clear();
                scales.extend(hits.iter().map(|h| out[h.0 as usize].start_scale));
                let pooled = median_in_place(scales).unwrap_or(0.0);
                is_outlier(&out[i], pooled, options)
            },
        )
        .collect();
    for (j, o) in out.iter_mut().zip(flags) {
        if o {
            j.outlier = true;
            j.normal = Vec3::zeros();
        }
    }
    Ok(out)
}
