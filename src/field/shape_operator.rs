//! The shape operator (second fundamental form) in a tangent frame, its principal
//! decomposition, and re-expression in another frame.

use crate::geometry::{Frame, Vec3};

/// Principal curvatures and directions at a point (DESIGN.md §1).
///
/// `k1 >= k2` (signed); `d1`, `d2` are unit tangent vectors with `d1 . d2 = 0` and
/// `d1 x d2 = n`. Directions are defined up to sign. Curvatures are in 1/length of the input
/// coordinates; positive where the surface bends away from its normal (a sphere with outward
/// normals has `k1 = k2 = 1/R`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrincipalCurvatures {
    /// Maximum principal curvature.
    pub k1: f64,
    /// Minimum principal curvature.
    pub k2: f64,
    /// Direction of `k1`.
    pub d1: Vec3,
    /// Direction of `k2`.
    pub d2: Vec3,
}

impl PrincipalCurvatures {
    /// Mean curvature `H = (k1 + k2) / 2`.
    pub fn mean(&self) -> f64 {
        0.5 * (self.k1 + self.k2)
    }

    /// Gaussian curvature `K = k1 k2`.
    pub fn gauss(&self) -> f64 {
        self.k1 * self.k2
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.k1.is_finite()
            && self.k2.is_finite()
            && self.d1.iter().all(|x| x.is_finite())
            && self.d2.iter().all(|x| x.is_finite())
    }

    /// Builds principal curvatures from values and the first direction, ordering them so that
    /// `k1 >= k2` and setting `d2 = n x d1` (so that `d1 x d2 = n`).
    pub fn from_values(ka: f64, kb: f64, da: Vec3, n: Vec3) -> Self {
        let (k1, k2, d1) = if ka >= kb {
            (ka, kb, da)
        } else {
            (kb, ka, n.cross(&da))
        };
        let d1 = (d1 - n * n.dot(&d1)).normalize();
        Self {
            k1,
            k2,
            d1,
            d2: n.cross(&d1),
        }
    }
}

/// The symmetric shape operator `S = [[a, b], [b, d]]` in the tangent frame `(u, v)` of `frame`:
/// `a = dn(u) . u`, `b = dn(u) . v = dn(v) . u`, `d = dn(v) . v` (DESIGN.md §1; thesis eq. 4.1).
/// The normal curvature in the unit tangent direction `t = x u + y v` is
/// `II(t) = a x^2 + 2 b x y + d y^2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeOperator {
    /// The frame the tensor is written in.
    pub frame: Frame,
    /// `dn(u) . u`.
    pub a: f64,
    /// `dn(u) . v`.
    pub b: f64,
    /// `dn(v) . v`.
    pub d: f64,
}

impl ShapeOperator {
    /// A tensor from its entries in `frame`.
    pub fn new(frame: Frame, a: f64, b: f64, d: f64) -> Self {
        Self { frame, a, b, d }
    }

    /// The tensor `k1 d1 d1^T + k2 d2 d2^T` written in `frame` (the inverse of
    /// [`ShapeOperator::principal`]); `d1` is projected onto the tangent plane of `frame`.
    pub fn from_principal(frame: Frame, p: &PrincipalCurvatures) -> Self {
        let x = p.d1.dot(&frame.u);
        let y = p.d1.dot(&frame.v);
        let l = (x * x + y * y).sqrt();
        let (c, s) = if l > 0.0 { (x / l, y / l) } else { (1.0, 0.0) };
        Self {
            frame,
            a: p.k1 * c * c + p.k2 * s * s,
            b: (p.k1 - p.k2) * c * s,
            d: p.k1 * s * s + p.k2 * c * c,
        }
    }

    /// Mean curvature, half the trace: `(a + d) / 2`.
    pub fn mean(&self) -> f64 {
        0.5 * (self.a + self.d)
    }

    /// Gaussian curvature, the determinant: `a d - b^2`.
    pub fn gauss(&self) -> f64 {
        self.a * self.d - self.b * self.b
    }

    /// Normal curvature along the tangent vector `t` (projected onto the tangent plane and
    /// normalised): `II(t)`.
    pub fn normal_curvature(&self, t: &Vec3) -> f64 {
        let x = t.dot(&self.frame.u);
        let y = t.dot(&self.frame.v);
        let l2 = x * x + y * y;
        (self.a * x * x + 2.0 * self.b * x * y + self.d * y * y) / l2
    }

    /// Eigen-decomposition of the symmetric 2x2 tensor: `k1,2 = (a + d)/2 +- sqrt(((a - d)/2)^2
    /// + b^2)`, and `d1 = cos(t) u + sin(t) v` with `t = atan2(2b, a - d) / 2`; `d2 = n x d1`.
    ///
    /// ```
    /// use curvest::field::ShapeOperator;
    /// use curvest::geometry::{Frame, Vec3};
    /// let s = ShapeOperator::new(Frame::from_normal(Vec3::z()), 0.0, 0.0, 2.0);
    /// let p = s.principal();
    /// assert_eq!((p.k1, p.k2), (2.0, 0.0));
    /// assert!((p.d1.dot(&s.frame.v).abs() - 1.0).abs() < 1e-15);
    /// ```
    pub fn principal(&self) -> PrincipalCurvatures {
        let h = 0.5 * (self.a + self.d);
        let q = 0.5 * (self.a - self.d);
        let r = q.hypot(self.b);
        let theta = 0.5 * self.b.atan2(q);
        let d1 = self.frame.tangent(theta.cos(), theta.sin());
        PrincipalCurvatures {
            k1: h + r,
            k2: h - r,
            d1,
            d2: self.frame.n.cross(&d1),
        }
    }

    /// The same tensor written in another frame at (nearly) the same place, as Rusinkiewicz 2004
    /// does (§3, "rotate_coord_sys"): the old frame is first rotated about `n_old x n_new` by the
    /// angle between the normals, so that its normal coincides with the new one, and the tensor
    /// is then expressed in the new tangent basis. With `R` the rotated old basis and
    /// `P = [[u_new . u_r, u_new . v_r], [v_new . u_r, v_new . v_r]]`, the result is `P S P^T`.
    pub fn reexpress(&self, target: &Frame) -> ShapeOperator {
        let (ur, vr) = rotate_tangents_onto(&self.frame, &target.n);
        let p00 = target.u.dot(&ur);
        let p01 = target.u.dot(&vr);
        let p10 = target.v.dot(&ur);
        let p11 = target.v.dot(&vr);
        // S' = P S P^T
        let (a, b, d) = (self.a, self.b, self.d);
        let s00 = p00 * (a * p00 + b * p01) + p01 * (b * p00 + d * p01);
        let s01 = p00 * (a * p10 + b * p11) + p01 * (b * p10 + d * p11);
        let s11 = p10 * (a * p10 + b * p11) + p11 * (b * p10 + d * p11);
        ShapeOperator {
            frame: *target,
            a: s00,
            b: s01,
            d: s11,
        }
    }
}

/// Rotates the tangents `(u, v)` of `frame` about `n x n_new` so that the frame's normal lands
/// on `n_new` (the minimal rotation). If the normals are opposite, the tangents are mirrored
/// (`u` kept, `v` negated), which is what the limit of the minimal rotation gives about `u`.
pub fn rotate_tangents_onto(frame: &Frame, n_new: &Vec3) -> (Vec3, Vec3) {
    let n = frame.n;
    let c = n.dot(n_new);
    if c <= -1.0 + 1e-15 {
        return (-frame.u, -frame.v);
    }
    // Rodrigues for the rotation taking n to n_new: x -> x c + (k x x) + k (k . x) / (1 + c),
    // with k = n x n_new (|k| = sin).
    let k = n.cross(n_new);
    let rot = |x: &Vec3| x * c + k.cross(x) + k * (k.dot(x) / (1.0 + c));
    (rot(&frame.u), rot(&frame.v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn principal_roundtrip() {
        let f = Frame::from_normal(Vec3::new(0.2, -0.3, 0.9).normalize());
        let s = ShapeOperator::new(f, 0.7, -0.4, -1.2);
        let p = s.principal();
        assert!(p.k1 >= p.k2);
        assert_relative_eq!(p.mean(), s.mean(), epsilon = 1e-14);
        assert_relative_eq!(p.gauss(), s.gauss(), epsilon = 1e-14);
        assert_relative_eq!(s.normal_curvature(&p.d1), p.k1, epsilon = 1e-14);
        assert_relative_eq!(s.normal_curvature(&p.d2), p.k2, epsilon = 1e-14);
        assert_relative_eq!(p.d1.cross(&p.d2), f.n, epsilon = 1e-14);
        let back = ShapeOperator::from_principal(f, &p);
        assert_relative_eq!(back.a, s.a, epsilon = 1e-14);
        assert_relative_eq!(back.b, s.b, epsilon = 1e-14);
        assert_relative_eq!(back.d, s.d, epsilon = 1e-14);
    }

    #[test]
    fn reexpress_same_normal_preserves_invariants_and_directions() {
        let n = Vec3::new(0.1, 0.5, 0.8).normalize();
        let f1 = Frame::from_normal(n);
        let f2 = Frame::from_normal_and_tangent(n, Vec3::new(0.3, -1.0, 0.2));
        let s = ShapeOperator::new(f1, 1.5, 0.3, -0.2);
        let t = s.reexpress(&f2);
        let (p, q) = (s.principal(), t.principal());
        assert_relative_eq!(p.k1, q.k1, epsilon = 1e-13);
        assert_relative_eq!(p.k2, q.k2, epsilon = 1e-13);
        assert_relative_eq!(p.d1.dot(&q.d1).abs(), 1.0, epsilon = 1e-13);
    }

    #[test]
    fn reexpress_tilted_normal_keeps_values() {
        let f1 = Frame::from_normal(Vec3::z());
        let f2 = Frame::from_normal(Vec3::new(0.0, 0.1, 1.0).normalize());
        let s = ShapeOperator::new(f1, 2.0, 0.0, 0.5);
        let t = s.reexpress(&f2);
        let q = t.principal();
        assert_relative_eq!(q.k1, 2.0, epsilon = 1e-13);
        assert_relative_eq!(q.k2, 0.5, epsilon = 1e-13);
        // the k1 direction was x; rotating about x leaves it x
        assert_relative_eq!(q.d1.x.abs(), 1.0, epsilon = 1e-13);
    }
}
