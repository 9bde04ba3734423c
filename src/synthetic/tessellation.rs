//! Tessellations of a surface's parameter domain for the accuracy suites (thesis §6.2, §6.3;
//! DESIGN.md §5): regular, non-uniform with valence switching ("half 3-12"), aspect ratio 3,
//! polar distortion, a mix of all, and decimated irregular meshes.
//!
//! Every tessellation is built in the unit square of normalised parameters `(s, t)` (mapped to
//! the domain by [`Domain::at`]), counter-clockwise there, so counter-clockwise around the
//! outward normal on the surface. Vertices on the seams of closed directions are then welded
//! (`s = 1` onto `s = 0`, `t = 1` onto `t = 0`), the edges that collapse to a pole become one
//! vertex, and the triangles that degenerate at a pole are dropped. Every vertex lies exactly
//! on the surface and carries the analytic ground truth of its parameters.
//!
//! The patterns follow the test meshes of E. Grinspun, Y. Gingold, J. Reisman, D. Zorin,
//! "Computing discrete shape operators on general meshes", Eurographics 2006 (thesis
//! Fig. 6.9), as far as the thesis describes them; the exact meshes are not published with
//! it, so these are our constructions in their spirit (documented on each variant).

use super::mesh::{regular_grid, SyntheticMesh};
use super::noise::GaussianStream;
use super::surface::{AnalyticSurface, Domain};
use crate::{Error, Result};
use std::collections::HashMap;
use std::f64::consts::TAU;

/// A tessellation pattern (see the module docs). Names for the CLI: [`Tessellation::name`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tessellation {
    /// The regular grid of [`regular_grid`] (valence 6), with cells about as long as wide on
    /// the surface (the grid counts are chosen from the mean lengths of the `u` and `v`
    /// parameter lines).
    Regular,
    /// "Half 3-12": non-uniform sampling and valence switching. A regular grid whose sampling
    /// density varies smoothly by a factor 3 in each direction (the warp
    /// `s -> s - a sin(2 pi s) / (2 pi)`, `a = 0.5`, which keeps seams glued), and in the half
    /// `s < 1/2` every triangle split at its centroid (1 to 3): there the grid vertices have
    /// valence 12 and the new ones valence 3, beside the valence-6 half. (A split whose
    /// triangles would fold on the surface, which can happen where the parametrisation is
    /// strongly anisotropic, is skipped.)
    NonUniform,
    /// The regular grid with cells 3 times longer along `u` than along `v` on the surface (on
    /// average over the surface: its triangles are right triangles with legs in ratio 3 where
    /// the metric is uniform, as on the cylinder).
    AspectRatio3,
    /// A polar grid: `K` concentric rings of `M = 8K` vertices around the domain's centre
    /// (rings are squares in the max norm, so the outermost is the domain's boundary), the
    /// centre of valence `M`: triangles near the centre are slivers of aspect about `K`.
    PolarDistortion,
    /// All of the above: the polar grid with `M ~ 4K` spokes (cells of aspect about 2 in the
    /// outer rings and more towards the centre; `M ~ 8K/3`, aspect 3 throughout the outer
    /// rings, folds coarse meshes of the cone's strongly curved base), its interior vertices jittered (from `seed`) by up to 15% of their
    /// shortest incident edge in each parameter, and the half `s < 1/2` split 1 to 3 (valences
    /// 3 and 12 beside the polar valences). Jitter moves and splits that would fold a triangle
    /// on the surface (its face normal more than 60 degrees from a corner's analytic normal)
    /// are skipped.
    Mixed,
    /// "Half refined": the regular grid with every triangle whose centroid has `s < 1/2` split
    /// 1 to 4 at its edge midpoints (in parameters), so that half of the surface carries four
    /// times the faces (twice the linear density) of the other half. The triangles beside the
    /// refined half whose edges gained a midpoint are split conformingly (1 to 2 across one
    /// midpoint, 1 to 3 across two), so the mesh stays manifold with no T-junction. A
    /// sampling density that changes by 2 across a line, as a scan's overlap or a locally
    /// refined model has: the density suite's second case.
    HalfRefined,
    /// Decimation of a dense regular mesh by quadric error (meshopt's `simplify`, after
    /// Garland and Heckbert 1997; standing for Matlab's `reducePatch` of thesis §6.3): the
    /// dense mesh has `approx_faces / (1 - reduction)` faces and is reduced to `approx_faces`.
    /// `reduction` is the removed fraction, in `[0, 0.99]` (the thesis uses 0.3 to 0.9).
    /// meshopt keeps the original vertex positions, so each remaining vertex keeps its
    /// parameters and analytic ground truth.
    Reduced(f64),
}

impl Tessellation {
    /// The noise-free irregular types of the tessellation suite (thesis §6.2).
    pub const IRREGULAR: [Tessellation; 4] = [
        Tessellation::NonUniform,
        Tessellation::AspectRatio3,
        Tessellation::PolarDistortion,
        Tessellation::Mixed,
    ];

    /// The name on the command line: `regular`, `non-uniform`, `aspect-3`, `polar`, `mixed`,
    /// `half-refined`, `reduced-50` (the percentage removed, rounded).
    pub fn name(&self) -> String {
        match self {
            Tessellation::Regular => "regular".into(),
            Tessellation::NonUniform => "non-uniform".into(),
            Tessellation::AspectRatio3 => "aspect-3".into(),
            Tessellation::PolarDistortion => "polar".into(),
            Tessellation::Mixed => "mixed".into(),
            Tessellation::HalfRefined => "half-refined".into(),
            Tessellation::Reduced(r) => format!("reduced-{}", (r * 100.0).round() as i64),
        }
    }
}

impl std::fmt::Display for Tessellation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

impl std::str::FromStr for Tessellation {
    type Err = Error;
    /// Parses [`Tessellation::name`]'s forms (also `half-3-12`, `aspect3`, `polar-distortion`,
    /// and `reduced-R` with `R` a percentage or a fraction).
    fn from_str(s: &str) -> Result<Self> {
        let s = s.trim().to_ascii_lowercase();
        let bad = || Error::InvalidParameter {
            name: "tessellation",
            reason: format!(
                "unknown tessellation `{s}` (expected regular, non-uniform, aspect-3, polar, \
                 mixed, half-refined or reduced-PERCENT)"
            ),
        };
        Ok(match s.as_str() {
            "regular" => Tessellation::Regular,
            "non-uniform" | "nonuniform" | "half-3-12" => Tessellation::NonUniform,
            "aspect-3" | "aspect3" | "aspect-ratio-3" => Tessellation::AspectRatio3,
            "polar" | "polar-distortion" => Tessellation::PolarDistortion,
            "mixed" => Tessellation::Mixed,
            "half-refined" => Tessellation::HalfRefined,
            other => {
                let r = other.strip_prefix("reduced-").ok_or_else(bad)?;
                let x: f64 = r.parse().map_err(|_| bad())?;
                let x = if x > 1.0 { x / 100.0 } else { x };
                check_reduction(x)?;
                Tessellation::Reduced(x)
            }
        })
    }
}

fn check_reduction(r: f64) -> Result<()> {
    if !(r.is_finite() && (0.0..=0.99).contains(&r)) {
        return Err(Error::InvalidParameter {
            name: "reduction",
            reason: format!("{r} is not in [0, 0.99]"),
        });
    }
    Ok(())
}

/// An edge by its two end points' welded keys ([`key`] of [`canonical`]), smaller first.
type WeldedEdge = ((i64, i64), (i64, i64));

/// A triangulation of the unit square of normalised parameters, before welding.
#[derive(Clone, Debug, Default)]
struct Planar {
    st: Vec<[f64; 2]>,
    tris: Vec<[u32; 3]>,
}

impl Planar {
    /// `(nu + 1) x (nv + 1)` grid vertices, cells split along `(i, j)-(i+1, j+1)`.
    fn grid(nu: usize, nv: usize) -> Self {
        let mut p = Planar::default();
        for j in 0..=nv {
            for i in 0..=nu {
                p.st.push([i as f64 / nu as f64, j as f64 / nv as f64]);
            }
        }
        let id = |i: usize, j: usize| (j * (nu + 1) + i) as u32;
        for j in 0..nv {
            for i in 0..nu {
                let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                p.tris.push([a, b, c]);
                p.tris.push([a, c, d]);
            }
        }
        p
    }

    /// The polar grid: centre `(1/2, 1/2)` and `k` rings of `m` vertices (`m` a multiple of 8,
    /// so the square's corners are vertices). Ring `r` in `1..=k` is the max-norm circle of
    /// radius `r / (2k)`.
    fn polar(k: usize, m: usize) -> Self {
        let mut p = Planar::default();
        p.st.push([0.5, 0.5]);
        for r in 1..=k {
            for j in 0..m {
                let rho = r as f64 / k as f64;
                let (sn, cs) = (TAU * j as f64 / m as f64).sin_cos();
                let norm = cs.abs().max(sn.abs());
                // exact boundary values on the outer ring (x or y is exactly +-1 there)
                p.st.push([0.5 + 0.5 * rho * (cs / norm), 0.5 + 0.5 * rho * (sn / norm)]);
            }
        }
        let id = |r: usize, j: usize| (1 + (r - 1) * m + (j % m)) as u32;
        for j in 0..m {
            p.tris.push([0, id(1, j), id(1, j + 1)]);
        }
        for r in 2..=k {
            for j in 0..m {
                let (a, b, c, d) = (id(r - 1, j), id(r, j), id(r, j + 1), id(r - 1, j + 1));
                p.tris.push([a, b, c]);
                p.tris.push([a, c, d]);
            }
        }
        p
    }

    /// Drops the triangles that the welding of `domain`'s seams and poles would collapse (so
    /// that [`Planar::split_half`] does not split them).
    fn prune(&mut self, domain: &Domain) {
        let st = &self.st;
        self.tris.retain(|t| {
            let [a, b, c] = t.map(|i| key(canonical(domain, st[i as usize])));
            a != b && b != c && a != c
        });
    }

    /// Whether triangle `t` is a proper triangle on `surface`: its 3D face normal is within 60
    /// degrees of the analytic normal at each corner that has one. The map from parameters to
    /// the surface is not linear, so a triangle that is fine in the parameter square can fold
    /// on the surface where the metric is strongly anisotropic (near the sphere's poles).
    fn proper_on(&self, surface: &dyn AnalyticSurface, t: [u32; 3]) -> bool {
        let d = surface.domain();
        let pts = t.map(|i| d.at(self.st[i as usize][0], self.st[i as usize][1]));
        let x = pts.map(|[u, v]| surface.position(u, v));
        let c = (x[1] - x[0]).cross(&(x[2] - x[0]));
        let l = c.norm();
        if !(l > 0.0 && l.is_finite()) {
            return false;
        }
        let n = c / l;
        pts.iter()
            .all(|&[u, v]| surface.normal(u, v).is_none_or(|m| m.dot(&n) > 0.5))
    }

    /// Splits every triangle whose centroid has `s < 1/2` into three at the centroid (in
    /// parameters), unless a resulting triangle would not be proper on the surface
    /// ([`Planar::proper_on`]); such triangles stay whole. Returns how many were kept whole.
    fn split_half(&mut self, surface: &dyn AnalyticSurface) -> usize {
        let mut out = Vec::with_capacity(self.tris.len() * 2);
        let mut kept = 0;
        let tris = std::mem::take(&mut self.tris);
        for [a, b, c] in tris {
            let (pa, pb, pc) = (
                self.st[a as usize],
                self.st[b as usize],
                self.st[c as usize],
            );
            let g = [(pa[0] + pb[0] + pc[0]) / 3.0, (pa[1] + pb[1] + pc[1]) / 3.0];
            if g[0] < 0.5 {
                let x = self.st.len() as u32;
                self.st.push(g);
                let sub = [[a, b, x], [b, c, x], [c, a, x]];
                if sub.iter().all(|&t| self.proper_on(surface, t)) {
                    out.extend_from_slice(&sub);
                    continue;
                }
                self.st.pop();
                kept += 1;
            }
            out.push([a, b, c]);
        }
        self.tris = out;
        kept
    }

    /// Splits every triangle whose centroid has `s < 1/2` into four at its edge midpoints (in
    /// parameters), then every other triangle conformingly across the midpoints its edges
    /// gained: one midpoint on edge `(a, b)` of `(a, b, c)` gives `(a, m, c)` and `(m, b, c)`;
    /// two or three midpoints give the 1-to-3 or 1-to-4 split. Winding is kept. Edges are
    /// matched after the welding of `domain`'s seams and poles.
    fn refine_half(&mut self, domain: &Domain) {
        // edges are keyed by their welded end points, so that an edge on a seam and its twin
        // on the other side share one midpoint, and an edge that welding collapses (along a
        // pole) gets none
        let welded: Vec<(i64, i64)> = self.st.iter().map(|&p| key(canonical(domain, p))).collect();
        let mut mid: HashMap<WeldedEdge, u32> = HashMap::new();
        let tris = std::mem::take(&mut self.tris);
        let edge = |a: u32, b: u32| {
            let (x, y) = (welded[a as usize], welded[b as usize]);
            (x.min(y), x.max(y))
        };
        for &[a, b, c] in &tris {
            let g =
                (self.st[a as usize][0] + self.st[b as usize][0] + self.st[c as usize][0]) / 3.0;
            if g < 0.5 {
                for (p, q) in [(a, b), (b, c), (c, a)] {
                    let e = edge(p, q);
                    if e.0 == e.1 {
                        continue;
                    }
                    mid.entry(e).or_insert_with(|| {
                        let (sp, sq) = (self.st[p as usize], self.st[q as usize]);
                        self.st.push([0.5 * (sp[0] + sq[0]), 0.5 * (sp[1] + sq[1])]);
                        (self.st.len() - 1) as u32
                    });
                }
            }
        }
        let mut out = Vec::with_capacity(tris.len() * 3);
        for t in tris {
            // rotate so that the split edges come first in a fixed pattern
            let m: [Option<u32>; 3] =
                std::array::from_fn(|k| mid.get(&edge(t[k], t[(k + 1) % 3])).copied());
            match m.iter().filter(|x| x.is_some()).count() {
                0 => out.push(t),
                1 => {
                    let k = m.iter().position(Option::is_some).unwrap_or(0);
                    let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                    let x = m[k].unwrap_or(a);
                    out.extend_from_slice(&[[a, x, c], [x, b, c]]);
                }
                2 => {
                    // the edge without a midpoint is (t[k+2], t[k]) for the k whose edges k and
                    // k + 1 are split
                    let k = (0..3)
                        .find(|&k| m[k].is_some() && m[(k + 1) % 3].is_some())
                        .unwrap_or(0);
                    let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                    let (x, y) = (m[k].unwrap_or(a), m[(k + 1) % 3].unwrap_or(b));
                    out.extend_from_slice(&[[a, x, c], [x, y, c], [x, b, y]]);
                }
                _ => {
                    let [a, b, c] = t;
                    let (x, y, z) = (m[0].unwrap_or(a), m[1].unwrap_or(b), m[2].unwrap_or(c));
                    out.extend_from_slice(&[[a, x, z], [x, b, y], [z, y, c], [x, y, z]]);
                }
            }
        }
        self.tris = out;
    }

    /// Moves every vertex strictly inside the square, in index order, by a uniform random
    /// offset of up to `amount` times its shortest incident edge (in parameters) in each
    /// coordinate, drawn from `g`; a move that would make an incident triangle improper on the
    /// surface ([`Planar::proper_on`]) is undone. Vertices on the square's edges (seams, poles,
    /// boundary) stay. Returns the number of undone moves.
    fn jitter(
        &mut self,
        surface: &dyn AnalyticSurface,
        amount: f64,
        g: &mut GaussianStream,
    ) -> usize {
        let mut incident: Vec<Vec<u32>> = vec![Vec::new(); self.st.len()];
        for (f, t) in self.tris.iter().enumerate() {
            for &i in t {
                incident[i as usize].push(f as u32);
            }
        }
        let mut undone = 0;
        for (i, inc) in incident.iter().enumerate() {
            let [s, t] = self.st[i];
            // draw before deciding, so the stream does not depend on the surface
            let (dx, dy) = (2.0 * g.uniform() - 1.0, 2.0 * g.uniform() - 1.0);
            if s <= 0.0 || s >= 1.0 || t <= 0.0 || t >= 1.0 || inc.is_empty() {
                continue;
            }
            let mut h = f64::INFINITY;
            for &f in inc {
                for &j in &self.tris[f as usize] {
                    if j as usize != i {
                        let q = self.st[j as usize];
                        h = h.min(((q[0] - s).powi(2) + (q[1] - t).powi(2)).sqrt());
                    }
                }
            }
            let moved = [s + amount * h * dx, t + amount * h * dy];
            if !(moved[0] > 0.0 && moved[0] < 1.0 && moved[1] > 0.0 && moved[1] < 1.0) {
                continue;
            }
            self.st[i] = moved;
            if !inc
                .iter()
                .all(|&f| self.proper_on(surface, self.tris[f as usize]))
            {
                self.st[i] = [s, t];
                undone += 1;
            }
        }
        undone
    }

    /// Applies `f` to every vertex.
    fn warp(&mut self, f: impl Fn([f64; 2]) -> [f64; 2]) {
        for p in &mut self.st {
            *p = f(*p);
        }
    }

    /// Welds seams and poles of `domain` and evaluates the surface.
    fn finish(self, surface: &dyn AnalyticSurface) -> Result<SyntheticMesh> {
        let d = surface.domain();
        let canon = |p: [f64; 2]| canonical(&d, p);
        let mut map: HashMap<(i64, i64), u32> = HashMap::new();
        let mut st: Vec<[f64; 2]> = Vec::new();
        let remap: Vec<u32> = self
            .st
            .iter()
            .map(|&p| {
                let c = canon(p);
                *map.entry(key(c)).or_insert_with(|| {
                    st.push(c);
                    (st.len() - 1) as u32
                })
            })
            .collect();
        let tris: Vec<[u32; 3]> = self
            .tris
            .iter()
            .map(|t| t.map(|i| remap[i as usize]))
            .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
            .collect();
        let params = st.iter().map(|&[s, t]| d.at(s, t)).collect();
        let mut m = SyntheticMesh::from_params(surface, params, tris)?;
        repair_folds(&mut m);
        Ok(m)
    }
}

/// Whether triangle `t` of `m` is proper: positive area and a face normal within 60 degrees of
/// the analytic normal at each corner that has one.
fn proper(m: &SyntheticMesh, t: [u32; 3]) -> bool {
    let [a, b, c] = t.map(|i| m.mesh.positions[i as usize]);
    let x = (b - a).cross(&(c - a));
    let l = x.norm();
    if !(l > 0.0 && l.is_finite()) {
        return false;
    }
    let n = x / l;
    t.iter().all(|&i| {
        let v = m.normals[i as usize];
        v == crate::geometry::Vec3::zeros() || v.dot(&n) > 0.5
    })
}

/// Flips the edges of improper triangles ([`proper`]) where the flip makes both triangles of
/// the pair proper and does not create an existing edge: the parameter-space pattern can put
/// three vertices on one ruling through the cone's apex, or fold thin triangles where the
/// parametrisation is strongly anisotropic. Up to 8 passes; returns the number of flips.
fn repair_folds(m: &mut SyntheticMesh) -> usize {
    let mut flips = 0;
    for _ in 0..8 {
        let tris = &m.mesh.triangles;
        let mut edge: HashMap<(u32, u32), usize> = HashMap::with_capacity(3 * tris.len());
        for (f, t) in tris.iter().enumerate() {
            for k in 0..3 {
                edge.insert((t[k], t[(k + 1) % 3]), f);
            }
        }
        let mut touched = vec![false; tris.len()];
        let mut changed = false;
        for f in 0..m.mesh.triangles.len() {
            let t = m.mesh.triangles[f];
            if touched[f] || proper(m, t) {
                continue;
            }
            for k in 0..3 {
                let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
                let Some(&g) = edge.get(&(b, a)) else {
                    continue;
                };
                if touched[g] {
                    continue;
                }
                let tg = m.mesh.triangles[g];
                let Some(&d) = tg.iter().find(|&&x| x != a && x != b) else {
                    continue;
                };
                if d == c || edge.contains_key(&(c, d)) || edge.contains_key(&(d, c)) {
                    continue;
                }
                let (n1, n2) = ([a, d, c], [d, b, c]);
                if proper(m, n1) && proper(m, n2) {
                    m.mesh.triangles[f] = n1;
                    m.mesh.triangles[g] = n2;
                    touched[f] = true;
                    touched[g] = true;
                    edge.insert((c, d), f);
                    edge.insert((d, c), g);
                    flips += 1;
                    changed = true;
                    break;
                }
            }
        }
        if !changed {
            break;
        }
    }
    flips
}

/// The representative of a normalised parameter point under the gluing of `d`: `s = 1` is
/// `s = 0` when closed in `u`, `t = 1` is `t = 0` when closed in `v`, a pole edge is `(0, t)`.
fn canonical(d: &Domain, [s, t]: [f64; 2]) -> [f64; 2] {
    let eps = 1e-12;
    let s = if d.closed_u && s >= 1.0 - eps { 0.0 } else { s };
    let t = if d.closed_v && t >= 1.0 - eps { 0.0 } else { t };
    if d.pole_v_min && t <= eps {
        [0.0, 0.0]
    } else if d.pole_v_max && t >= 1.0 - eps {
        [0.0, 1.0]
    } else {
        [s, t]
    }
}

/// Welding key of a canonical point (1e-9 resolution).
fn key(p: [f64; 2]) -> (i64, i64) {
    ((p[0] * 1e9).round() as i64, (p[1] * 1e9).round() as i64)
}

/// Mean 3D lengths of the `u` lines (`t` fixed) and the `v` lines (`s` fixed) of a domain,
/// from 64-segment polylines at 16 offsets.
fn line_lengths(surface: &dyn AnalyticSurface, d: &Domain) -> (f64, f64) {
    let (n, m) = (64, 16);
    let mut lu = 0.0;
    let mut lv = 0.0;
    for j in 0..m {
        let c = (j as f64 + 0.5) / m as f64;
        let pos = |s: f64, t: f64| {
            let [u, v] = d.at(s, t);
            surface.position(u, v)
        };
        for i in 0..n {
            let (a, b) = (i as f64 / n as f64, (i + 1) as f64 / n as f64);
            lu += (pos(b, c) - pos(a, c)).norm();
            lv += (pos(c, b) - pos(c, a)).norm();
        }
    }
    (lu / m as f64, lv / m as f64)
}

/// Grid counts `(nu, nv)` with about `cells` cells whose 3D length along `u` is `ratio` times
/// that along `v` on average, at least the minimum the domain needs.
fn grid_counts(surface: &dyn AnalyticSurface, cells: f64, ratio: f64) -> (usize, usize) {
    let d = surface.domain();
    let (lu, lv) = line_lengths(surface, &d);
    let nu = (cells * lu / (ratio * lv)).sqrt().round().max(1.0);
    let nv = (cells / nu).round().max(1.0);
    let min_u = if d.closed_u { 3.0 } else { 1.0 };
    let min_v = if d.closed_v {
        3.0
    } else if d.pole_v_min && d.pole_v_max {
        2.0
    } else {
        1.0
    };
    (nu.max(min_u) as usize, nv.max(min_v) as usize)
}

/// A multiple of 8 near `x`, at least 8.
fn multiple_of_8(x: f64) -> usize {
    ((x / 8.0).round().max(1.0) as usize) * 8
}

/// Tessellates `surface`'s parameter domain with `tessellation` at about `approx_faces`
/// triangles (rounding to grid counts and the triangles dropped at poles change the count by a
/// few percent). `seed` drives the jitter of [`Tessellation::Mixed`]; the other patterns are
/// deterministic and ignore it. The result carries the analytic ground truth per vertex and
/// the exclusion mask ([`SyntheticMesh::exclusion_mask`]).
///
/// Errors if `approx_faces < 8`, more than `1e8`, or the reduction is out of range.
///
/// ```
/// use curvest::synthetic::{tessellate, Tessellation, Torus};
/// let m = tessellate(&Torus::default(), Tessellation::NonUniform, 2000, 0).unwrap();
/// assert!((m.mesh.face_count() as f64 / 2000.0 - 1.0).abs() < 0.2);
/// ```
pub fn tessellate(
    surface: &dyn AnalyticSurface,
    tessellation: Tessellation,
    approx_faces: usize,
    seed: u64,
) -> Result<SyntheticMesh> {
    if !(8..=100_000_000).contains(&approx_faces) {
        return Err(Error::InvalidParameter {
            name: "approx_faces",
            reason: format!("{approx_faces} is not in [8, 1e8]"),
        });
    }
    let f = approx_faces as f64;
    match tessellation {
        Tessellation::Regular => {
            let (nu, nv) = grid_counts(surface, f / 2.0, 1.0);
            regular_grid(surface, nu, nv)
        }
        Tessellation::AspectRatio3 => {
            let (nu, nv) = grid_counts(surface, f / 2.0, 3.0);
            regular_grid(surface, nu, nv)
        }
        Tessellation::NonUniform => {
            let (nu, nv) = grid_counts(surface, f / 4.0, 1.0);
            let mut p = Planar::grid(nu, nv);
            let a = 0.5;
            let w = |x: f64| {
                if x <= 0.0 || x >= 1.0 {
                    x
                } else {
                    x - a * (TAU * x).sin() / TAU
                }
            };
            p.warp(|[s, t]| [w(s), w(t)]);
            p.prune(&surface.domain());
            p.split_half(surface);
            p.finish(surface)
        }
        Tessellation::PolarDistortion => {
            // faces = M (2K - 1) with M = 8K: about 16 K^2
            let k = (f / 16.0).sqrt().round().max(2.0) as usize;
            let m = multiple_of_8(8.0 * k as f64);
            Planar::polar(k, m).finish(surface)
        }
        Tessellation::Mixed => {
            // faces = 2 M (2K - 1) (half of them split 1 to 3) with M = 4K: about 16 K^2
            let k = (f / 16.0).sqrt().round().max(2.0) as usize;
            let m = multiple_of_8(4.0 * k as f64);
            let mut g = GaussianStream::new(seed);
            let mut p = Planar::polar(k, m);
            p.prune(&surface.domain());
            p.jitter(surface, 0.15, &mut g);
            p.split_half(surface);
            p.finish(surface)
        }
        Tessellation::HalfRefined => {
            // faces: 2 N cells, half of them split 1 to 4: about 5 N
            let (nu, nv) = grid_counts(surface, f / 5.0, 1.0);
            let mut p = Planar::grid(nu, nv);
            p.prune(&surface.domain());
            p.refine_half(&surface.domain());
            p.finish(surface)
        }
        Tessellation::Reduced(r) => {
            check_reduction(r)?;
            let dense = tessellate(surface, Tessellation::Regular, (f / (1.0 - r)) as usize, 0)?;
            decimate(surface, &dense, approx_faces)
        }
    }
}

/// Quadric-error decimation of `dense` to about `target_faces` faces with meshopt's
/// `simplify` (no locked border; error limit 1, relative to the mesh extent, so the face
/// target governs), then the unreferenced vertices dropped (the rest renumbered in order of
/// first use). Orientation is kept (meshopt collapses edges and keeps winding); vertices keep
/// their positions, so their parameters carry over and the ground truth is re-evaluated from
/// them. `dense` must have been made from `surface` (its `params` are used). Triangles left
/// with zero area or folded (see the fold repair of the module docs) get their edge flipped.
pub fn decimate(
    surface: &dyn AnalyticSurface,
    dense: &SyntheticMesh,
    target_faces: usize,
) -> Result<SyntheticMesh> {
    let indices: Vec<u32> = dense.mesh.triangles.iter().flatten().copied().collect();
    let verts: Vec<[f32; 3]> = dense
        .mesh
        .positions
        .iter()
        .map(|p| [p.x as f32, p.y as f32, p.z as f32])
        .collect();
    let out = meshopt::simplify_decoder(
        &indices,
        &verts,
        3 * target_faces,
        1.0,
        meshopt::SimplifyOptions::None,
        None,
    );
    let mut keep = vec![u32::MAX; dense.vertex_count()];
    let mut params = Vec::new();
    let mut tris = Vec::with_capacity(out.len() / 3);
    for t in out.chunks_exact(3) {
        let mut tri = [0u32; 3];
        for (k, &i) in t.iter().enumerate() {
            let i = i as usize;
            if keep[i] == u32::MAX {
                keep[i] = params.len() as u32;
                params.push(dense.params[i]);
            }
            tri[k] = keep[i];
        }
        if tri[0] != tri[1] && tri[1] != tri[2] && tri[0] != tri[2] {
            tris.push(tri);
        }
    }
    let mut m = SyntheticMesh::from_params(surface, params, tris)?;
    // collapses towards the cone's apex can leave three vertices on one ruling (zero area)
    repair_folds(&mut m);
    Ok(m)
}
