//! Orthonormal tangent frames.

use super::Vec3;

/// A right-handed orthonormal frame `(u, v, n)` with `u x v = n`, the local coordinate system in
/// which every per-vertex fit is done (DESIGN.md §1, §6).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// First tangent direction.
    pub u: Vec3,
    /// Second tangent direction, `n x u`.
    pub v: Vec3,
    /// Unit normal.
    pub n: Vec3,
}

impl Frame {
    /// A frame around the unit normal `n`, chosen by the branch-light construction of
    /// T. Duff et al., "Building an orthonormal basis, revisited", JCGT 2017. The tangent choice
    /// is arbitrary but deterministic; results that matter (principal values and 3D directions)
    /// do not depend on it.
    ///
    /// ```
    /// use curvest::geometry::{Frame, Vec3};
    /// let f = Frame::from_normal(Vec3::new(0.0, 0.6, 0.8));
    /// assert!((f.u.cross(&f.v) - f.n).norm() < 1e-15);
    /// ```
    pub fn from_normal(n: Vec3) -> Self {
        let sign = 1.0f64.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let u = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let v = Vec3::new(b, sign + n.y * n.y * a, -n.y);
        Self { u, v, n }
    }

    /// A frame from a normal and a preferred first tangent, which is projected onto the tangent
    /// plane (falls back to [`Frame::from_normal`] if it is parallel to `n`).
    pub fn from_normal_and_tangent(n: Vec3, t: Vec3) -> Self {
        let u = t - n * n.dot(&t);
        let l = u.norm();
        if l.is_nan() || l <= 1e-300 {
            return Self::from_normal(n);
        }
        let u = u / l;
        Self {
            u,
            v: n.cross(&u),
            n,
        }
    }

    /// Coordinates `(x . u, x . v, x . n)` of a vector in this frame.
    #[inline]
    pub fn local(&self, x: &Vec3) -> Vec3 {
        Vec3::new(x.dot(&self.u), x.dot(&self.v), x.dot(&self.n))
    }

    /// The world vector with local coordinates `(a, b)` in the tangent plane.
    #[inline]
    pub fn tangent(&self, a: f64, b: f64) -> Vec3 {
        self.u * a + self.v * b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_are_orthonormal_and_right_handed() {
        for n in [
            Vec3::z(),
            -Vec3::z(),
            Vec3::x(),
            Vec3::new(1.0, -2.0, 0.5).normalize(),
            Vec3::new(1e-9, 0.0, -1.0).normalize(),
        ] {
            let f = Frame::from_normal(n);
            assert!((f.u.norm() - 1.0).abs() < 1e-14);
            assert!((f.v.norm() - 1.0).abs() < 1e-14);
            assert!(f.u.dot(&f.v).abs() < 1e-14);
            assert!((f.u.cross(&f.v) - n).norm() < 1e-14);
        }
    }
}
