//! Helpers shared by the integration tests: error statistics against the analytic ground truth,
//! and checks of the invariances.
#![allow(dead_code, clippy::needless_range_loop)]

use curvest::field::CurvatureField;
use curvest::geometry::{TriMesh, Vec3};
use curvest::synthetic::{Similarity, SyntheticMesh};
use proptest::test_runner::TestCaseError;

/// RMS errors over the evaluated vertices (outside the 2-ring of the boundary and the apex).
#[derive(Clone, Copy, Debug)]
pub struct Errors {
    pub k1: f64,
    pub k2: f64,
    pub h: f64,
    pub k: f64,
    /// Evaluated vertices without an estimate.
    pub missing: usize,
    /// Evaluated vertices.
    pub count: usize,
}

pub fn errors(m: &SyntheticMesh, f: &CurvatureField) -> Errors {
    errors_with_mask(m, f, &m.exclusion_mask())
}

pub fn errors_with_mask(m: &SyntheticMesh, f: &CurvatureField, excluded: &[bool]) -> Errors {
    let (mut s1, mut s2, mut sh, mut sk) = (0.0, 0.0, 0.0, 0.0);
    let (mut n, mut missing, mut count) = (0usize, 0usize, 0usize);
    for i in 0..m.vertex_count() {
        if excluded[i] {
            continue;
        }
        let Some(t) = m.curvature[i] else { continue };
        count += 1;
        let Some(e) = f.values[i] else {
            missing += 1;
            continue;
        };
        s1 += (e.k1 - t.k1).powi(2);
        s2 += (e.k2 - t.k2).powi(2);
        sh += (e.mean() - t.mean()).powi(2);
        sk += (e.gauss() - t.gauss()).powi(2);
        n += 1;
    }
    let r = |s: f64| (s / n.max(1) as f64).sqrt();
    Errors {
        k1: r(s1),
        k2: r(s2),
        h: r(sh),
        k: r(sk),
        missing,
        count,
    }
}

/// Absolute errors |H_est - H_true| at the evaluated vertices with an estimate.
pub fn abs_mean_errors(m: &SyntheticMesh, f: &CurvatureField) -> Vec<f64> {
    let ex = m.exclusion_mask();
    (0..m.vertex_count())
        .filter(|&i| !ex[i])
        .filter_map(|i| Some((f.values[i]?.mean() - m.curvature[i]?.mean()).abs()))
        .collect()
}

/// The `q`-quantile (0..1) of a sample, by sorting.
pub fn quantile(mut x: Vec<f64>, q: f64) -> f64 {
    x.sort_by(f64::total_cmp);
    if x.is_empty() {
        return f64::NAN;
    }
    x[((x.len() - 1) as f64 * q).round() as usize]
}

/// Least-squares slope of log(err) against log(h).
pub fn loglog_slope(h: &[f64], err: &[f64]) -> f64 {
    let xs: Vec<f64> = h.iter().map(|x| x.ln()).collect();
    let ys: Vec<f64> = err.iter().map(|x| x.ln()).collect();
    let n = xs.len() as f64;
    let mx = xs.iter().sum::<f64>() / n;
    let my = ys.iter().sum::<f64>() / n;
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    sxy / sxx
}

/// RMS over evaluated vertices of |C_est - C_true| (sign-corrected for the directions' sign
/// ambiguity), relative to the largest analytic |C| entry on the mesh.
pub fn derivative_error(m: &SyntheticMesh, f: &CurvatureField) -> f64 {
    let ex = m.exclusion_mask();
    let d = f.derivatives.as_ref().expect("derivatives requested");
    let mut max_true: f64 = 0.0;
    let (mut s, mut n) = (0.0, 0usize);
    for i in 0..m.vertex_count() {
        if ex[i] {
            continue;
        }
        let (Some(t), Some(ct)) = (m.curvature[i], m.derivatives[i]) else {
            continue;
        };
        max_true = ct.c.iter().fold(max_true, |a, x| a.max(x.abs()));
        let (Some(e), Some(ce)) = (f.values[i], d[i]) else {
            continue;
        };
        let s1 = e.d1.dot(&t.d1).signum();
        let s2 = e.d2.dot(&t.d2).signum();
        let ct = [s1 * ct.c[0], s2 * ct.c[1], s1 * ct.c[2], s2 * ct.c[3]];
        s += (0..4).map(|k| (ce.c[k] - ct[k]).powi(2)).sum::<f64>();
        n += 1;
    }
    (s / n.max(1) as f64).sqrt() / max_true
}

/// Bit patterns of every number in a field, for determinism checks.
pub fn bits(f: &CurvatureField) -> Vec<u64> {
    let mut out = Vec::new();
    for v in &f.values {
        match v {
            Some(p) => {
                out.extend([p.k1, p.k2].map(f64::to_bits));
                out.extend(p.d1.iter().chain(p.d2.iter()).map(|x| x.to_bits()));
            }
            None => out.push(u64::MAX),
        }
    }
    if let Some(d) = &f.derivatives {
        for c in d {
            match c {
                Some(c) => out.extend(c.c.map(f64::to_bits)),
                None => out.push(u64::MAX),
            }
        }
    }
    for col in &f.diagnostics {
        out.extend(col.values.iter().map(|v| v.map_or(u64::MAX, f64::to_bits)));
    }
    out
}

fn close(a: f64, b: f64, scale: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * scale
}

/// `b` was estimated on the mesh of `a` transformed by `t`: k scales by 1/s, directions rotate,
/// C scales by 1/s^2 (with the signs of the directions matched).
pub fn check_similarity(
    a: &CurvatureField,
    b: &CurvatureField,
    t: &Similarity,
    rel: f64,
) -> Result<(), TestCaseError> {
    let s = t.scale;
    for (i, (pa, pb)) in a.values.iter().zip(&b.values).enumerate() {
        let (Some(pa), Some(pb)) = (pa, pb) else {
            if pa.is_some() != pb.is_some() {
                return Err(TestCaseError::fail(format!(
                    "vertex {i}: estimated in one only"
                )));
            }
            continue;
        };
        let kscale = (pa.k1.abs() + pa.k2.abs()).max(1e-3) / s;
        if !close(pb.k1, pa.k1 / s, kscale, rel) || !close(pb.k2, pa.k2 / s, kscale, rel) {
            return Err(TestCaseError::fail(format!(
                "vertex {i}: k = ({}, {}) vs expected ({}, {})",
                pb.k1,
                pb.k2,
                pa.k1 / s,
                pa.k2 / s
            )));
        }
        let gap = (pa.k1 - pa.k2).abs() / (pa.k1.abs() + pa.k2.abs()).max(1e-300);
        if gap > 1e-4 {
            let r1: Vec3 = t.rotation * pa.d1;
            let dot = r1.dot(&pb.d1).abs();
            // direction error ~ rounding / gap
            if 1.0 - dot > rel / gap {
                return Err(TestCaseError::fail(format!(
                    "vertex {i}: d1 rotated off by {}",
                    1.0 - dot
                )));
            }
            if let (Some(da), Some(db)) = (&a.derivatives, &b.derivatives) {
                if let (Some(ca), Some(cb)) = (da[i], db[i]) {
                    let s1 = r1.dot(&pb.d1).signum();
                    let s2 = (t.rotation * pa.d2).dot(&pb.d2).signum();
                    let exp = [s1 * ca.c[0], s2 * ca.c[1], s1 * ca.c[2], s2 * ca.c[3]]
                        .map(|x| x / (s * s));
                    let cs = ca.c.iter().fold(1e-3f64, |m, x| m.max(x.abs())) / (s * s);
                    for k in 0..4 {
                        if !close(cb.c[k], exp[k], cs, 1e3 * rel / gap) {
                            return Err(TestCaseError::fail(format!(
                                "vertex {i}: C[{k}] = {} vs {}",
                                cb.c[k], exp[k]
                            )));
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

/// A random relabelling of vertices and faces (and a cyclic rotation of each face's corners,
/// which keeps its orientation). Returns the mesh and `perm` with `new vertex j = old perm[j]`.
pub fn permuted(m: &TriMesh, seed: u64) -> (TriMesh, Vec<usize>) {
    let mut state = seed | 1;
    let mut next = move || {
        // xorshift64*
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        state.wrapping_mul(0x2545_F491_4F6C_DD1D)
    };
    let n = m.vertex_count();
    let mut perm: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        perm.swap(i, (next() % (i as u64 + 1)) as usize);
    }
    let mut inv = vec![0u32; n];
    for (new, &old) in perm.iter().enumerate() {
        inv[old] = new as u32;
    }
    let mut faces: Vec<[u32; 3]> = m
        .triangles
        .iter()
        .map(|t| {
            let t = t.map(|x| inv[x as usize]);
            match next() % 3 {
                0 => t,
                1 => [t[1], t[2], t[0]],
                _ => [t[2], t[0], t[1]],
            }
        })
        .collect();
    for i in (1..faces.len()).rev() {
        faces.swap(i, (next() % (i as u64 + 1)) as usize);
    }
    let positions = perm.iter().map(|&o| m.positions[o]).collect();
    (TriMesh::new(positions, faces).unwrap(), perm)
}

/// `b` is the estimate on the permuted mesh: `b[j]` must equal `a[perm[j]]` up to the rounding
/// of summing the same terms in another order.
pub fn check_permutation(
    a: &CurvatureField,
    b: &CurvatureField,
    perm: &[usize],
    rel: f64,
) -> Result<(), TestCaseError> {
    for (j, &i) in perm.iter().enumerate() {
        match (a.values[i], b.values[j]) {
            (Some(p), Some(q)) => {
                let sc = 1.0 + p.k1.abs() + p.k2.abs();
                if !close(p.k1, q.k1, sc, rel) || !close(p.k2, q.k2, sc, rel) {
                    return Err(TestCaseError::fail(format!("vertex {i}: {p:?} vs {q:?}")));
                }
            }
            (None, None) => {}
            _ => {
                return Err(TestCaseError::fail(format!(
                    "vertex {i}: estimated in one only"
                )))
            }
        }
    }
    Ok(())
}
