//! The updated normal-section method of the thesis (§3.2).

use nalgebra::{Matrix3, Vector3};

use super::common::{field, gather, mesh_of, pos, solve_spd, Marks};
use crate::curvature::{CurvatureEstimator, Surface};
use crate::field::{CurvatureField, ShapeOperator, Status};
use crate::geometry::{Frame, MeshGeometry, Point3, Vec3};
use crate::{Error, Result};

/// The anisotropic normal-section method of E. Kalogerakis's thesis, §3.2 (an extension of
/// Hameiri and Shimshoni 2003 and Simari et al. 2006), step by step:
///
/// 1. **Directions** (§3.2.3). `directions` (default 8) tangent directions
///    `t_j = cos(theta_j) u + sin(theta_j) v`, `theta_j = j pi / directions`, in the vertex
///    frame whose `u` is the tangent projection of the edge to the one-ring neighbour of
///    smallest index (so that the sampling follows the mesh under rotations and face flips).
/// 2. **Normal section** (§3.2.1). The plane `Q_j` through the vertex `p` spanned by `t_j` and
///    `n` (normal `n x t_j`) is intersected with the edges of the one-ring that are not incident
///    on the vertex (eq. 3.2: `t = -(m . (P_k - p)) / (m . (P_l - P_k))`, `m = n x t_j`), giving
///    one starting point on each side of `p`. Each side is then walked across the mesh: from a
///    point inside an edge the next crossing lies on one of the two other edges of the face
///    beyond it; from a vertex, on an edge of its one-ring (the one that advances furthest).
///    Points are stored in the plane's coordinates `x = (X - p) . t_j`, `y = (X - p) . n`,
///    with the normal linearly interpolated along the crossed edge. The polyline always grows
///    on the side whose next point is closer to `p`.
/// 3. **Quadratic fit with normals and weights** (§3.2.2, eq. 3.5). After each new point the
///    curve `y = a x^2` is fitted by weighted least squares to the positions (residual
///    `a x_i^2 - y_i`) and the normals; the weights are
///    `w_i = (|x_i - x_{i-1}| + |x_{i+1} - x_i|) / (2 d_i^2)` along each side (`x_0 = 0` the
///    centre, `d_i^2 = x_i^2 + y_i^2`) and `w_K = |x_K - x_{K-1}| / d_K^2` for the last point.
/// 4. **Stopping criterion** (§3.2.2). With `r_max = max_i |y_i - a x_i^2|`, the growth stops
///    (and the point that broke it is dropped) as soon as `r_max > r_tol`, where `r_tol` is the
///    maximum residual of the first fit to the centre and the two starting points (the thesis's
///    default), never below `1e-9` times their mean distance to `p` (so that a starting fit
///    that is exact up to rounding does not stop the growth on rounding alone). It also stops at
///    the boundary, or after `max_points` points.
/// 5. **Euler-formula fit** (§3.2.3, eq. 3.6–3.8). The section curvatures `k_j = -2 a_j` give
///    `k(theta) = a0 + b cos 2theta + c sin 2theta` by least squares with the weights
///    `W_j = 1 / Ehat_j^2`, `Ehat_j = E_j / max_j E_j`, `E_j` the sum of squared position
///    residuals of section `j` (`Ehat` is floored at `1e-3`, so that an exact section does not
///    get an infinite weight). The shape operator in the vertex frame is
///    `[[a0 + b, c], [c, a0 - b]]`, since `II(theta) = (A + D)/2 + (A - D)/2 cos 2theta + B sin 2theta`.
///
/// **Sign.** `y` is measured along the normal, so a sphere with outward normals has
/// `y ~ -x^2 / (2R)`, `a = -1/(2R)`: the normal curvature is `-2a` (DESIGN.md §1).
///
/// **Deviation from eq. 3.5.** The thesis adds `sum w x tan(phi) sign(y)` to the numerator and
/// `sum w x^2` to the denominator, with `phi` the angle between the interpolated and the
/// vertex normal. Read literally this uses the slope `a x` where the parabola's is `2 a x`, has
/// the wrong sign for `x < 0`, and adds terms of different units (not scale invariant). Here a
/// normal with in-plane slope `s = -(N . t) / (N . n)` is used through the height it implies
/// for the parabola through `p` with that slope at `x`, `x s / 2`, giving the residual
/// `a x^2 - x s / 2` next to the position residual:
/// `a = sum w x^2 (y + x s / 2) / (2 sum w x^4)` (points whose normal faces away keep their
/// position term only).
///
/// A section that finds fewer than two points is skipped; fewer than three usable sections
/// leave the vertex without an estimate ([`Status::InsufficientNeighbours`]).
///
/// ```
/// use curvest::curvature::baselines::NormalSections;
/// let ns = NormalSections::default().with_directions(4).unwrap();
/// assert_eq!(ns.directions, 4);
/// assert!(NormalSections::default().with_directions(2).is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NormalSections {
    /// Number of section directions in `[0, pi)`; default 8 (the thesis's), at least 3.
    pub directions: usize,
    /// Maximum number of points per section (both sides); default 64.
    pub max_points: usize,
}

impl Default for NormalSections {
    fn default() -> Self {
        Self {
            directions: 8,
            max_points: 64,
        }
    }
}

impl NormalSections {
    /// The default (8 directions).
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the number of directions (at least 3).
    pub fn with_directions(mut self, n: usize) -> Result<Self> {
        if n < 3 {
            return Err(Error::InvalidParameter {
                name: "directions",
                reason: format!("at least 3 are needed for the Euler fit, got {n}"),
            });
        }
        self.directions = n;
        Ok(self)
    }

    /// Sets the maximum number of points per section (at least 2).
    pub fn with_max_points(mut self, n: usize) -> Result<Self> {
        if n < 2 {
            return Err(Error::InvalidParameter {
                name: "max_points",
                reason: format!("at least 2, got {n}"),
            });
        }
        self.max_points = n;
        Ok(self)
    }
}

/// Where a section point lies.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Loc {
    /// Inside the edge `(a, b)`.
    Edge(u32, u32),
    /// At a vertex.
    Vertex(u32),
}

/// A section point: location, plane coordinates, in-plane slope from the normal (if usable).
#[derive(Clone, Copy, Debug)]
struct Pt {
    loc: Loc,
    x: f64,
    y: f64,
    slope: Option<f64>,
}

/// The plane of one section.
struct Plane {
    p: Point3,
    t: Vec3,
    n: Vec3,
    m: Vec3,
}

impl Plane {
    #[inline]
    fn g(&self, g: &MeshGeometry<'_>, i: u32) -> f64 {
        self.m.dot(&(g.mesh.positions[i as usize] - self.p))
    }

    fn point(&self, x: Point3, nrm: Vec3, loc: Loc) -> Pt {
        let d = x - self.p;
        let (nx, ny) = (nrm.dot(&self.t), nrm.dot(&self.n));
        Pt {
            loc,
            x: d.dot(&self.t),
            y: d.dot(&self.n),
            slope: (ny > 1e-12).then(|| -nx / ny),
        }
    }

    /// The crossing of the plane with edge `(a, b)`, if any (a vertex where `g` vanishes).
    fn cross(&self, g: &MeshGeometry<'_>, a: u32, b: u32) -> Option<Pt> {
        let (ga, gb) = (self.g(g, a), self.g(g, b));
        let (pa, pb) = (g.mesh.positions[a as usize], g.mesh.positions[b as usize]);
        // a vertex within 1e-9 edge lengths of the plane is on it (regular grids put vertices
        // exactly on some sections; the snap keeps the walk the same under rounding)
        let snap = 1e-9 * (pb - pa).norm();
        if ga.abs() <= snap {
            return Some(self.vertex(g, a));
        }
        if gb.abs() <= snap {
            return Some(self.vertex(g, b));
        }
        if ga * gb > 0.0 {
            return None;
        }
        let s = ga / (ga - gb);
        let x = pa + (pb - pa) * s;
        let nrm = g.vertex_normals[a as usize] * (1.0 - s) + g.vertex_normals[b as usize] * s;
        let l = nrm.norm();
        let nrm = if l > 0.0 { nrm / l } else { Vec3::zeros() };
        Some(self.point(x, nrm, Loc::Edge(a, b)))
    }

    fn vertex(&self, g: &MeshGeometry<'_>, w: u32) -> Pt {
        self.point(
            g.mesh.positions[w as usize],
            g.vertex_normals[w as usize],
            Loc::Vertex(w),
        )
    }
}

/// The next crossing after `cur` on the side `sign` (+1 or -1), marking the faces it passes.
fn step(g: &MeshGeometry<'_>, q: &Plane, cur: &Pt, sign: f64, faces: &mut Marks) -> Option<Pt> {
    match cur.loc {
        Loc::Edge(a, b) => {
            for &f in g.topology.vertex_faces.row(a as usize) {
                let fu = f as usize;
                let t = g.mesh.triangles[fu];
                if !t.contains(&b) || faces.contains(fu) || !g.face_ok(fu) {
                    continue;
                }
                faces.insert(fu);
                let c = *t.iter().find(|&&x| x != a && x != b)?;
                if let Some(pt) = q.cross(g, a, c).or_else(|| q.cross(g, b, c)) {
                    return Some(pt);
                }
            }
            None
        }
        Loc::Vertex(w) => {
            let mut best: Option<Pt> = None;
            for &f in g.topology.vertex_faces.row(w as usize) {
                let fu = f as usize;
                if faces.contains(fu) || !g.face_ok(fu) {
                    continue;
                }
                let t = g.mesh.triangles[fu];
                let k = t.iter().position(|&x| x == w)?;
                let (b, c) = (t[(k + 1) % 3], t[(k + 2) % 3]);
                if let Some(pt) = q.cross(g, b, c) {
                    if pt.loc != Loc::Vertex(w)
                        && sign * pt.x > sign * cur.x
                        && best.is_none_or(|bp: Pt| sign * pt.x > sign * bp.x)
                    {
                        best = Some(pt);
                    }
                }
            }
            for &f in g.topology.vertex_faces.row(w as usize) {
                faces.insert(f as usize);
            }
            best
        }
    }
}

/// Weighted fit of `y = a x^2` over both sides (`sides[s]` ordered outward); returns
/// `(a, r_max, sum of squared residuals)`.
fn fit(sides: &[Vec<Pt>; 2]) -> Option<(f64, f64, f64)> {
    let (mut num, mut den) = (0.0, 0.0);
    for side in sides {
        for (i, pt) in side.iter().enumerate() {
            let prev = if i == 0 { 0.0 } else { side[i - 1].x };
            let d2 = pt.x * pt.x + pt.y * pt.y;
            if !pos(d2) {
                continue;
            }
            let w = if i + 1 < side.len() {
                ((pt.x - prev).abs() + (side[i + 1].x - pt.x).abs()) / (2.0 * d2)
            } else {
                (pt.x - prev).abs() / d2
            };
            let x2 = pt.x * pt.x;
            num += w * x2 * pt.y;
            den += w * x2 * x2;
            if let Some(s) = pt.slope {
                num += w * x2 * pt.x * s / 2.0;
                den += w * x2 * x2;
            }
        }
    }
    if !pos(den) {
        return None;
    }
    let a = num / den;
    let (mut rmax, mut e) = (0.0f64, 0.0);
    for pt in sides.iter().flatten() {
        let r = pt.y - a * pt.x * pt.x;
        rmax = rmax.max(r.abs());
        e += r * r;
    }
    a.is_finite().then_some((a, rmax, e))
}

struct Scratch {
    faces: Marks,
    sides: [Vec<Pt>; 2],
    sections: Vec<(f64, f64, f64)>,
}

/// One section: `(curvature, sum of squared residuals)`.
fn section(
    g: &MeshGeometry<'_>,
    q: &Plane,
    v: usize,
    max_points: usize,
    s: &mut Scratch,
) -> Option<(f64, f64)> {
    s.faces.next();
    s.sides[0].clear();
    s.sides[1].clear();
    // starting points: crossings of the link edges, nearest on each side
    let mut start: [Option<Pt>; 2] = [None, None];
    for &f in g.topology.vertex_faces.row(v) {
        let fu = f as usize;
        s.faces.insert(fu);
        if !g.face_ok(fu) {
            continue;
        }
        let t = g.mesh.triangles[fu];
        let k = t.iter().position(|&x| x as usize == v)?;
        if let Some(pt) = q.cross(g, t[(k + 1) % 3], t[(k + 2) % 3]) {
            if pt.x == 0.0 {
                continue;
            }
            let side = usize::from(pt.x < 0.0);
            let d = pt.x * pt.x + pt.y * pt.y;
            if start[side].is_none_or(|o: Pt| d < o.x * o.x + o.y * o.y) {
                start[side] = Some(pt);
            }
        }
    }
    let sign = [1.0, -1.0];
    let mut next: [Option<Pt>; 2] = [None, None];
    for (k, st) in start.iter().enumerate() {
        if let Some(pt) = st {
            s.sides[k].push(*pt);
            next[k] = step(g, q, pt, sign[k], &mut s.faces);
        }
    }
    // one-sided (boundary): the first two points of the side
    if s.sides[0].len() + s.sides[1].len() < 2 {
        let k = if s.sides[0].is_empty() { 1 } else { 0 };
        let pt = next[k].take()?;
        s.sides[k].push(pt);
        next[k] = step(g, q, &pt, sign[k], &mut s.faces);
    }
    let (_, r0, _) = fit(&s.sides)?;
    let dmean = s
        .sides
        .iter()
        .flatten()
        .map(|p| (p.x * p.x + p.y * p.y).sqrt())
        .sum::<f64>()
        / (s.sides[0].len() + s.sides[1].len()) as f64;
    let rtol = r0.max(1e-9 * dmean);
    let mut best = fit(&s.sides)?;
    while s.sides[0].len() + s.sides[1].len() < max_points {
        let d = |p: &Option<Pt>| p.map(|p| p.x * p.x + p.y * p.y);
        let k = match (d(&next[0]), d(&next[1])) {
            (None, None) => break,
            (Some(_), None) => 0,
            (None, Some(_)) => 1,
            (Some(a), Some(b)) => usize::from(b < a),
        };
        let Some(pt) = next[k] else { break };
        s.sides[k].push(pt);
        match fit(&s.sides) {
            Some(f) if f.1 <= rtol => {
                best = f;
                next[k] = step(g, q, &pt, sign[k], &mut s.faces);
            }
            _ => {
                s.sides[k].pop();
                break;
            }
        }
    }
    Some((-2.0 * best.0, best.2))
}

fn vertex(
    g: &MeshGeometry<'_>,
    cfg: &NormalSections,
    v: usize,
    s: &mut Scratch,
) -> Result<crate::field::PrincipalCurvatures, Status> {
    let n = g.frame(v).ok_or(Status::NoNormal)?.n;
    // the directions start at the neighbour of smallest index, so that they follow the mesh
    // under rotations (a frame from the normal alone would not) and under flipping the faces
    let first = *g
        .topology
        .one_ring
        .row(v)
        .iter()
        .min()
        .ok_or(Status::InsufficientNeighbours)?;
    let fr =
        Frame::from_normal_and_tangent(n, g.mesh.positions[first as usize] - g.mesh.positions[v]);
    s.sections.clear();
    for j in 0..cfg.directions {
        let th = std::f64::consts::PI * j as f64 / cfg.directions as f64;
        let t = fr.tangent(th.cos(), th.sin());
        let q = Plane {
            p: g.mesh.positions[v],
            t,
            n: fr.n,
            m: fr.n.cross(&t),
        };
        if let Some((k, e)) = section(g, &q, v, cfg.max_points, s) {
            s.sections.push((th, k, e));
        }
    }
    if s.sections.len() < 3 {
        return Err(Status::InsufficientNeighbours);
    }
    let emax = s.sections.iter().map(|x| x.2).fold(0.0f64, f64::max);
    let mut m = Matrix3::zeros();
    let mut r = Vector3::zeros();
    for &(th, k, e) in &s.sections {
        let ehat = if emax > 0.0 {
            (e / emax).max(1e-3)
        } else {
            1.0
        };
        let w = 1.0 / (ehat * ehat);
        let row = Vector3::new(1.0, (2.0 * th).cos(), (2.0 * th).sin());
        m += row * row.transpose() * w;
        r += row * (w * k);
    }
    let x = solve_spd(&m, &r, 1e-12).ok_or(Status::InsufficientNeighbours)?;
    Ok(ShapeOperator::new(fr, x[0] + x[1], x[2], x[0] - x[1]).principal())
}

impl CurvatureEstimator for NormalSections {
    fn name(&self) -> &str {
        "normal-sections"
    }

    fn estimate(&self, surface: Surface<'_>) -> Result<CurvatureField> {
        let g = mesh_of(&surface, self.name())?;
        if self.directions < 3 || self.max_points < 2 {
            return Err(Error::InvalidParameter {
                name: "directions",
                reason: "at least 3 directions and 2 points per section".into(),
            });
        }
        let nf = g.mesh.face_count();
        let res = gather(
            g.vertex_count(),
            || Scratch {
                faces: Marks::new(nf),
                sides: [Vec::new(), Vec::new()],
                sections: Vec::new(),
            },
            |s, v| vertex(g, self, v, s),
        );
        Ok(field(res))
    }
}
