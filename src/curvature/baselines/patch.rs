//! The surface patch inside a ball: the connected set of faces reached from a vertex, each
//! clipped to the ball, and the patch's area moments.

use nalgebra::Matrix3;

use super::common::{pos, Marks};
use crate::geometry::{MeshGeometry, Vec3};

/// Area moments of a surface patch about a point `p`: `m0 = int dA`, `m1 = int (x - p) dA`,
/// `m2 = int (x - p)(x - p)^T dA`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Moments {
    pub(crate) m0: f64,
    pub(crate) m1: Vec3,
    pub(crate) m2: Matrix3<f64>,
}

impl Moments {
    pub(crate) fn zero() -> Self {
        Self {
            m0: 0.0,
            m1: Vec3::zeros(),
            m2: Matrix3::zeros(),
        }
    }

    /// Adds the exact moments of the triangle `(a, b, c)` (coordinates relative to `p`):
    /// `A`, `A (a + b + c) / 3` and `(A / 12) (a a^T + b b^T + c c^T + s s^T)`, `s = a + b + c`.
    fn add_triangle(&mut self, a: &Vec3, b: &Vec3, c: &Vec3) {
        let area = 0.5 * (b - a).cross(&(c - a)).norm();
        if !pos(area) {
            return;
        }
        let s = a + b + c;
        self.m0 += area;
        self.m1 += s * (area / 3.0);
        self.m2 += (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose())
            * (area / 12.0);
    }
}

/// Squared distance from the origin to the triangle `(a, b, c)` (C. Ericson, "Real-time
/// collision detection", 2005, §5.1.5, closest point on a triangle).
fn dist2_to_triangle(a: &Vec3, b: &Vec3, c: &Vec3) -> f64 {
    let p = Vec3::zeros();
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a.norm_squared();
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b.norm_squared();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + ab * v).norm_squared();
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c.norm_squared();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + ac * w).norm_squared();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + (c - b) * w).norm_squared();
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (a + ab * v + ac * w).norm_squared()
}

/// The parameters `t` in `[0, 1]` where the segment `a + t (b - a)` crosses the sphere
/// `|x| = r`, in increasing order.
pub(crate) fn segment_sphere(a: &Vec3, b: &Vec3, r: f64) -> ([f64; 2], usize) {
    let d = b - a;
    let qa = d.norm_squared();
    let qb = 2.0 * a.dot(&d);
    let qc = a.norm_squared() - r * r;
    let disc = qb * qb - 4.0 * qa * qc;
    let mut out = [0.0; 2];
    let mut n = 0;
    if !pos(qa) || disc < 0.0 {
        return (out, 0);
    }
    let sq = disc.sqrt();
    // numerically stable roots
    let q = -0.5 * (qb + sq.copysign(qb));
    let (mut t0, mut t1) = if q != 0.0 {
        (q / qa, qc / q)
    } else {
        (0.0, 0.0)
    };
    if t0 > t1 {
        std::mem::swap(&mut t0, &mut t1);
    }
    for t in [t0, t1] {
        if (0.0..=1.0).contains(&t) && (n == 0 || t > out[0]) {
            out[n] = t;
            n += 1;
        }
    }
    (out, n)
}

/// Length of the part of the segment `(a, b)` inside the ball `|x| <= r`.
pub(crate) fn segment_length_in_ball(a: &Vec3, b: &Vec3, r: f64) -> f64 {
    let d = b - a;
    let qa = d.norm_squared();
    if !pos(qa) {
        return 0.0;
    }
    let qb = 2.0 * a.dot(&d);
    let qc = a.norm_squared() - r * r;
    let disc = qb * qb - 4.0 * qa * qc;
    if disc <= 0.0 {
        return 0.0;
    }
    let sq = disc.sqrt();
    let t0 = ((-qb - sq) / (2.0 * qa)).max(0.0);
    let t1 = ((-qb + sq) / (2.0 * qa)).min(1.0);
    (t1 - t0).max(0.0) * qa.sqrt()
}

/// Adds the moments of triangle `(a, b, c)` clipped to the ball `|x| <= r`. Triangles crossing
/// the sphere are split in four at their edge midpoints until their longest edge is below
/// `r / 8` (or `depth` reaches 6); then the polygon bounded by the triangle's edges inside the
/// ball and the chords between the exact crossing points is added. The chords of length `s`
/// miss circular segments of height at most `s^2 / (8 r) <= r / 512`.
fn add_clipped(m: &mut Moments, a: &Vec3, b: &Vec3, c: &Vec3, r: f64, depth: u32) {
    let r2 = r * r;
    let inside = [
        a.norm_squared() <= r2,
        b.norm_squared() <= r2,
        c.norm_squared() <= r2,
    ];
    if inside.iter().all(|&x| x) {
        m.add_triangle(a, b, c);
        return;
    }
    if dist2_to_triangle(a, b, c) >= r2 {
        return;
    }
    let longest = (b - a)
        .norm_squared()
        .max((c - b).norm_squared())
        .max((a - c).norm_squared());
    if depth < 6 && longest > r2 / 64.0 {
        let (ab, bc, ca) = ((a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5);
        add_clipped(m, a, &ab, &ca, r, depth + 1);
        add_clipped(m, &ab, b, &bc, r, depth + 1);
        add_clipped(m, &ca, &bc, c, r, depth + 1);
        add_clipped(m, &ab, &bc, &ca, r, depth + 1);
        return;
    }
    // clip: walk the edges, keep inside corners and the crossing points
    let pts = [a, b, c];
    let mut poly = [Vec3::zeros(); 9];
    let mut n = 0;
    for k in 0..3 {
        let (p, q) = (pts[k], pts[(k + 1) % 3]);
        if inside[k] {
            poly[n] = *p;
            n += 1;
        }
        let (ts, nt) = segment_sphere(p, q, r);
        for &t in &ts[..nt] {
            if t > 0.0 && t < 1.0 {
                poly[n] = p + (q - p) * t;
                n += 1;
            }
        }
    }
    for k in 1..n.saturating_sub(1) {
        m.add_triangle(&poly[0], &poly[k], &poly[k + 1]);
    }
}

/// Per-thread scratch for [`ball_patch`].
#[derive(Clone, Debug)]
pub(crate) struct PatchScratch {
    pub(crate) face_marks: Marks,
    pub(crate) queue: Vec<u32>,
    /// The faces of the last patch (those meeting the ball).
    pub(crate) faces: Vec<u32>,
}

impl PatchScratch {
    pub(crate) fn new(face_count: usize) -> Self {
        Self {
            face_marks: Marks::new(face_count),
            queue: Vec::new(),
            faces: Vec::new(),
        }
    }
}

/// The patch of the surface inside the ball of radius `r` around vertex `v`: the faces reached
/// from `v`'s faces through faces that meet the ball (sharing a vertex), clipped to it. Returns
/// the moments about `p_v`; `scratch.faces` lists the faces that meet the ball.
pub(crate) fn ball_patch(g: &MeshGeometry<'_>, v: usize, r: f64, s: &mut PatchScratch) -> Moments {
    let p = g.mesh.positions[v];
    let mut m = Moments::zero();
    s.face_marks.next();
    s.queue.clear();
    s.faces.clear();
    for &f in g.topology.vertex_faces.row(v) {
        if s.face_marks.insert(f as usize) {
            s.queue.push(f);
        }
    }
    let mut head = 0;
    while head < s.queue.len() {
        let f = s.queue[head] as usize;
        head += 1;
        if !g.face_ok(f) {
            continue;
        }
        let [a, b, c] = g.mesh.corners(f).map(|x| x - p);
        if dist2_to_triangle(&a, &b, &c) >= r * r {
            continue;
        }
        add_clipped(&mut m, &a, &b, &c, r, 0);
        s.faces.push(f as u32);
        for &w in &g.mesh.triangles[f] {
            for &h in g.topology.vertex_faces.row(w as usize) {
                if s.face_marks.insert(h as usize) {
                    s.queue.push(h);
                }
            }
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{NormalWeighting, Point3};

    #[test]
    fn flat_disc_moments() {
        // a flat square grid: the patch in a ball of radius r around the centre is a disc of
        // area pi r^2 and second moment pi r^4 / 4 per tangent axis. The chord error is at most
        // s^2/(8r) per unit of boundary with s <= r/8, i.e. a relative area error below
        // 2 pi r (r / 512) / (pi r^2) ~ 4e-3; it is far smaller in practice (the segments are
        // thin): we allow 2e-3.
        let n = 21;
        let m = crate::synthetic::testing::grid_mesh(n, n, |i, j| {
            Point3::new(i as f64 - 10.0, j as f64 - 10.0, 0.0)
        });
        let g = MeshGeometry::new(&m, NormalWeighting::Area);
        let mut s = PatchScratch::new(m.face_count());
        let v = 10 * n + 10;
        let r = 4.3;
        let mo = ball_patch(&g, v, r, &mut s);
        let pi = std::f64::consts::PI;
        assert!((mo.m0 / (pi * r * r) - 1.0).abs() < 2e-3, "{}", mo.m0);
        assert!((mo.m2[(0, 0)] / (pi * r.powi(4) / 4.0) - 1.0).abs() < 4e-3);
        assert!(mo.m1.norm() < 1e-3 * r * mo.m0);
    }

    #[test]
    fn segment_clip_lengths() {
        let a = Vec3::new(-2.0, 0.0, 0.0);
        let b = Vec3::new(2.0, 0.0, 0.0);
        assert!((segment_length_in_ball(&a, &b, 1.0) - 2.0).abs() < 1e-15);
        assert!((segment_length_in_ball(&Vec3::zeros(), &b, 1.0) - 1.0).abs() < 1e-15);
        assert_eq!(
            segment_length_in_ball(&a, &Vec3::new(-1.5, 0.0, 0.0), 1.0),
            0.0
        );
    }
}
