//! Parametric surfaces with analytic normals, principal curvatures and curvature derivatives.
//!
//! Every surface is a map `x(u, v)` from a parameter rectangle ([`Domain`]) to R^3, written so
//! that `x_u x x_v` points to the *outward* side (away from the enclosed volume or the axis; up
//! for the monkey saddle's graph; along `x_u x x_v` for the helicoid, which has no inside). With
//! this choice a triangle that winds counter-clockwise in the `(u, v)` plane winds
//! counter-clockwise around the outward normal in space, as DESIGN.md §1 requires.
//!
//! The second fundamental form follows DESIGN.md §1 (`II(X, Y) = dn(X) . Y`, positive on a
//! sphere with outward normals), which in coefficients is
//! `L = -n . x_uu`, `M = -n . x_uv`, `N = -n . x_vv`: the opposite of the sign most textbooks
//! print, because they take `II = n . d^2 x`.

use crate::field::{CurvatureDerivative, PrincipalCurvatures, ShapeOperator};
use crate::geometry::{Frame, Point3, Vec3};
use nalgebra::Matrix3;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// The parameter rectangle `[u0, u1] x [v0, v1]` of a surface and how its edges are glued.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    /// `[u0, u1]`.
    pub u: [f64; 2],
    /// `[v0, v1]`.
    pub v: [f64; 2],
    /// `x(u0, v) = x(u1, v)`: the surface is closed around `u` (periodic), so a mesh has no seam.
    pub closed_u: bool,
    /// `x(u, v0) = x(u, v1)`: closed around `v`.
    pub closed_v: bool,
    /// The edge `v = v0` collapses to a single point (a pole; needs `closed_u`).
    pub pole_v_min: bool,
    /// The edge `v = v1` collapses to a single point (a pole or the cone's apex; needs `closed_u`).
    pub pole_v_max: bool,
}

impl Domain {
    /// The point of the domain at normalised coordinates `(s, t)` in `[0, 1]^2`:
    /// `(u0 + s (u1 - u0), v0 + t (v1 - v0))`.
    #[inline]
    pub fn at(&self, s: f64, t: f64) -> [f64; 2] {
        [
            self.u[0] + s * (self.u[1] - self.u[0]),
            self.v[0] + t * (self.v[1] - self.v[0]),
        ]
    }

    /// Width `u1 - u0` and height `v1 - v0`.
    pub fn extent(&self) -> [f64; 2] {
        [self.u[1] - self.u[0], self.v[1] - self.v[0]]
    }
}

/// The analytic first and second partial derivatives of a parametrisation at `(u, v)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Derivatives {
    /// `dx/du`.
    pub xu: Vec3,
    /// `dx/dv`.
    pub xv: Vec3,
    /// `d^2x/du^2`.
    pub xuu: Vec3,
    /// `d^2x/dudv`.
    pub xuv: Vec3,
    /// `d^2x/dv^2`.
    pub xvv: Vec3,
}

/// First and second fundamental forms `I = [[E, F], [F, G]]`, `II = [[L, M], [M, N]]` in the
/// parameter basis `(x_u, x_v)`, with the sign of DESIGN.md §1 (`L = -n . x_uu`, ...).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FundamentalForms {
    /// `[E, F, G] = [x_u.x_u, x_u.x_v, x_v.x_v]`.
    pub first: [f64; 3],
    /// `[L, M, N] = [-n.x_uu, -n.x_uv, -n.x_vv]`.
    pub second: [f64; 3],
    /// Unit normal `x_u x x_v / |x_u x x_v|`.
    pub normal: Vec3,
}

impl FundamentalForms {
    /// The forms from (analytic or numerical) partial derivatives; `None` where `x_u x x_v`
    /// vanishes (relative to `|x_u| |x_v|`, below 1e-12) or is not finite.
    pub fn from_derivatives(d: &Derivatives) -> Option<Self> {
        let c = d.xu.cross(&d.xv);
        let l = c.norm();
        if !(l.is_finite() && l > 1e-12 * d.xu.norm() * d.xv.norm()) {
            return None;
        }
        let n = c / l;
        Some(Self {
            first: [d.xu.dot(&d.xu), d.xu.dot(&d.xv), d.xv.dot(&d.xv)],
            second: [-n.dot(&d.xuu), -n.dot(&d.xuv), -n.dot(&d.xvv)],
            normal: n,
        })
    }

    /// Coefficients `(alpha, beta)` of a tangent vector `w = alpha x_u + beta x_v`, from
    /// `I (alpha, beta)^T = (w . x_u, w . x_v)^T`.
    pub fn coefficients(&self, d: &Derivatives, w: &Vec3) -> [f64; 2] {
        let [e, f, g] = self.first;
        let (p, q) = (w.dot(&d.xu), w.dot(&d.xv));
        let det = e * g - f * f;
        [(g * p - f * q) / det, (e * q - f * p) / det]
    }

    /// The shape operator in the frame `(x_u / |x_u|, n x x_u / |x_u|, n)`:
    /// `S_ab = II(t_a, t_b)` with `II(a, b) = a^T [[L, M], [M, N]] b` on coefficient vectors.
    pub fn shape_operator(&self, d: &Derivatives) -> ShapeOperator {
        let n = self.normal;
        let t1 = d.xu.normalize();
        let t2 = n.cross(&t1);
        let c1 = self.coefficients(d, &t1);
        let c2 = self.coefficients(d, &t2);
        let [l, m, nn] = self.second;
        let ii =
            |a: [f64; 2], b: [f64; 2]| a[0] * (l * b[0] + m * b[1]) + a[1] * (m * b[0] + nn * b[1]);
        ShapeOperator::new(
            Frame { u: t1, v: t2, n },
            ii(c1, c1),
            ii(c1, c2),
            ii(c2, c2),
        )
    }
}

/// The 3x3 symmetric tensor `T = k1 d1 d1^T + k2 d2 d2^T` of a principal decomposition: the
/// second fundamental form extended by `T n = 0`. It is a smooth field even at umbilics, where
/// the directions are not.
pub fn ambient_tensor(p: &PrincipalCurvatures) -> Matrix3<f64> {
    p.d1 * p.d1.transpose() * p.k1 + p.d2 * p.d2.transpose() * p.k2
}

/// A parametric surface patch with analytic differential geometry (thesis ch. 6 test surfaces).
///
/// Required: the domain, the position and its first and second partial derivatives. Defaults
/// derive everything else from the fundamental forms (analytic, exact up to rounding); surfaces
/// override them where the parametrisation is singular (the sphere's poles) or a closed form is
/// available (curvature derivatives of the sphere, torus and cylinder).
pub trait AnalyticSurface: Send + Sync {
    /// A short name (`sphere`, `torus`, ...).
    fn name(&self) -> &'static str;

    /// The parameter domain.
    fn domain(&self) -> Domain;

    /// The point `x(u, v)`.
    fn position(&self, u: f64, v: f64) -> Point3;

    /// The analytic partial derivatives at `(u, v)`.
    fn derivatives(&self, u: f64, v: f64) -> Derivatives;

    /// The fundamental forms; `None` where the parametrisation is singular.
    fn fundamental_forms(&self, u: f64, v: f64) -> Option<FundamentalForms> {
        FundamentalForms::from_derivatives(&self.derivatives(u, v))
    }

    /// The unit outward normal `x_u x x_v / |x_u x x_v|`; `None` where undefined (the cone's
    /// apex).
    fn normal(&self, u: f64, v: f64) -> Option<Vec3> {
        self.fundamental_forms(u, v).map(|f| f.normal)
    }

    /// The shape operator (DESIGN.md §1) in some tangent frame at `(u, v)`.
    fn shape_operator(&self, u: f64, v: f64) -> Option<ShapeOperator> {
        let d = self.derivatives(u, v);
        FundamentalForms::from_derivatives(&d).map(|f| f.shape_operator(&d))
    }

    /// Principal curvatures and directions (`k1 >= k2`, `d1 x d2 = n`), the eigen-decomposition
    /// of [`AnalyticSurface::shape_operator`]; `None` where undefined.
    fn principal(&self, u: f64, v: f64) -> Option<PrincipalCurvatures> {
        self.shape_operator(u, v).map(|s| s.principal())
    }

    /// The derivative of the second fundamental form in the principal frame
    /// ([`CurvatureDerivative`]): `C_ijk = (D_{e_k} II)(e_i, e_j)` with `e_1 = d1`, `e_2 = d2`
    /// of [`AnalyticSurface::principal`] at the same point.
    ///
    /// Default (numerical): with the smooth ambient tensor `T = k1 d1 d1^T + k2 d2 d2^T`
    /// ([`ambient_tensor`]), `(D_X II)(Y, Z) = Y^T (D_X T) Z` for tangent `X, Y, Z` (the
    /// normal parts of `D_X Y` are annihilated because `T Z` is tangent). `T_u`, `T_v` are taken
    /// by central differences of the analytic `T` with step `h = 1e-5 max(1, extent)`; the
    /// truncation error is `h^2 |T'''| / 6` (about 1e-9 relative for the default surfaces) and
    /// the rounding error about `1e-16 |T| / h` (about 1e-11). Then `D_e T = alpha T_u +
    /// beta T_v` for `e = alpha x_u + beta x_v`. Returns
    /// `[d1 T_{d1} d1, d1 T_{d2} d1, d1 T_{d2} d2, d2 T_{d2} d2]`. `None` where the principal
    /// frame is undefined at the point or at the difference stencil.
    fn curvature_derivative(&self, u: f64, v: f64) -> Option<CurvatureDerivative> {
        numerical_curvature_derivative(self, u, v)
    }
}

/// The default of [`AnalyticSurface::curvature_derivative`] (documented there), callable for
/// any surface, for example to check an override.
pub fn numerical_curvature_derivative<S: AnalyticSurface + ?Sized>(
    s: &S,
    u: f64,
    v: f64,
) -> Option<CurvatureDerivative> {
    let d = s.derivatives(u, v);
    let forms = FundamentalForms::from_derivatives(&d)?;
    let p = s.principal(u, v)?;
    let ext = s.domain().extent();
    let hu = 1e-5 * ext[0].abs().max(1.0);
    let hv = 1e-5 * ext[1].abs().max(1.0);
    let t = |a: f64, b: f64| s.principal(a, b).map(|q| ambient_tensor(&q));
    let tu = (t(u + hu, v)? - t(u - hu, v)?) / (2.0 * hu);
    let tv = (t(u, v + hv)? - t(u, v - hv)?) / (2.0 * hv);
    let dir = |e: &Vec3| {
        let [a, b] = forms.coefficients(&d, e);
        tu * a + tv * b
    };
    let t1 = dir(&p.d1);
    let t2 = dir(&p.d2);
    let c = [
        p.d1.dot(&(t1 * p.d1)),
        p.d1.dot(&(t2 * p.d1)),
        p.d1.dot(&(t2 * p.d2)),
        p.d2.dot(&(t2 * p.d2)),
    ];
    c.iter()
        .all(|x| x.is_finite())
        .then_some(CurvatureDerivative { c })
}

// ---------------------------------------------------------------------------------------------

/// Sphere of radius `R`: `x = R (cos v cos u, cos v sin u, sin v)`, `u` the longitude in
/// `[0, 2 pi)` (closed), `v` the latitude in `[-pi/2, pi/2]` (poles at both ends).
/// `k1 = k2 = 1/R` (thesis ch. 6 a), every point umbilic; `d1` is then an arbitrary tangent
/// (from [`Frame::from_normal`]); the curvature derivative is zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Radius `R > 0`.
    pub radius: f64,
}

impl Default for Sphere {
    fn default() -> Self {
        Self { radius: 1.0 }
    }
}

impl AnalyticSurface for Sphere {
    fn name(&self) -> &'static str {
        "sphere"
    }
    fn domain(&self) -> Domain {
        Domain {
            u: [0.0, TAU],
            v: [-FRAC_PI_2, FRAC_PI_2],
            closed_u: true,
            closed_v: false,
            pole_v_min: true,
            pole_v_max: true,
        }
    }
    fn position(&self, u: f64, v: f64) -> Point3 {
        let r = self.radius;
        Point3::new(r * v.cos() * u.cos(), r * v.cos() * u.sin(), r * v.sin())
    }
    fn derivatives(&self, u: f64, v: f64) -> Derivatives {
        let r = self.radius;
        let (su, cu, sv, cv) = (u.sin(), u.cos(), v.sin(), v.cos());
        Derivatives {
            xu: Vec3::new(-cv * su, cv * cu, 0.0) * r,
            xv: Vec3::new(-sv * cu, -sv * su, cv) * r,
            xuu: Vec3::new(-cv * cu, -cv * su, 0.0) * r,
            xuv: Vec3::new(sv * su, -sv * cu, 0.0) * r,
            xvv: Vec3::new(-cv * cu, -cv * su, -sv) * r,
        }
    }
    /// `x / R`, defined at the poles too.
    fn normal(&self, u: f64, v: f64) -> Option<Vec3> {
        Some(Vec3::new(v.cos() * u.cos(), v.cos() * u.sin(), v.sin()))
    }
    fn shape_operator(&self, u: f64, v: f64) -> Option<ShapeOperator> {
        let k = 1.0 / self.radius;
        let n = self.normal(u, v)?;
        Some(ShapeOperator::new(Frame::from_normal(n), k, 0.0, k))
    }
    fn curvature_derivative(&self, _u: f64, _v: f64) -> Option<CurvatureDerivative> {
        Some(CurvatureDerivative { c: [0.0; 4] })
    }
}

/// Torus with centre radius `c` and tube radius `a` (`c > a > 0`), thesis ch. 6 b:
/// `x = ((c + a cos v) cos u, (c + a cos v) sin u, a sin v)`, `u, v` in `[0, 2 pi)`, closed in
/// both. With outward normals (DESIGN.md §1) `k1 = k_tube = 1/a` along the tube circle (`x_v`)
/// and `k2 = k_ring = cos v / (c + a cos v)` along the ring (`x_u`); `H = (c + 2a cos v) /
/// (2a (c + a cos v))`, `K = cos v / (a (c + a cos v))`. (The thesis prints `-H` and `-k_ring`,
/// for inward normals.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Torus {
    /// Centre (ring) radius `c`.
    pub ring_radius: f64,
    /// Tube radius `a < c`.
    pub tube_radius: f64,
}

impl Default for Torus {
    fn default() -> Self {
        Self {
            ring_radius: 2.0,
            tube_radius: 1.0,
        }
    }
}

impl AnalyticSurface for Torus {
    fn name(&self) -> &'static str {
        "torus"
    }
    fn domain(&self) -> Domain {
        Domain {
            u: [0.0, TAU],
            v: [0.0, TAU],
            closed_u: true,
            closed_v: true,
            pole_v_min: false,
            pole_v_max: false,
        }
    }
    fn position(&self, u: f64, v: f64) -> Point3 {
        let (c, a) = (self.ring_radius, self.tube_radius);
        let rho = c + a * v.cos();
        Point3::new(rho * u.cos(), rho * u.sin(), a * v.sin())
    }
    fn derivatives(&self, u: f64, v: f64) -> Derivatives {
        let (c, a) = (self.ring_radius, self.tube_radius);
        let (su, cu, sv, cv) = (u.sin(), u.cos(), v.sin(), v.cos());
        let rho = c + a * cv;
        Derivatives {
            xu: Vec3::new(-su, cu, 0.0) * rho,
            xv: Vec3::new(-sv * cu, -sv * su, cv) * a,
            xuu: Vec3::new(-cu, -su, 0.0) * rho,
            xuv: Vec3::new(sv * su, -sv * cu, 0.0) * a,
            xvv: Vec3::new(-cv * cu, -cv * su, -sv) * a,
        }
    }
    /// Closed form. `k1 = 1/a` is constant, so `C111 = d1(k1) = 0` and `C112 = d2(k1) = 0`;
    /// `k2 = cos v / (c + a cos v)` depends on `v` only, so `C222 = d2(k2) = 0` (`d2` is along
    /// `x_u`), and by Codazzi `C122 = (D_{d2} II)(d1, d2) = d1(k2) = sigma / a * dk2/dv =
    /// -sigma c sin v / (a (c + a cos v)^2)`, with `d1 = sigma x_v / a`, `sigma = +-1` the sign
    /// of the returned `d1`. (In a principal frame `(D_X II)(e_i, e_i) = X(k_i)` because
    /// `<D_X e_i, e_i> = 0`.)
    fn curvature_derivative(&self, u: f64, v: f64) -> Option<CurvatureDerivative> {
        let (c, a) = (self.ring_radius, self.tube_radius);
        let p = self.principal(u, v)?;
        let d = self.derivatives(u, v);
        let sigma = p.d1.dot(&d.xv).signum();
        let rho = c + a * v.cos();
        let c122 = -sigma * c * v.sin() / (a * rho * rho);
        Some(CurvatureDerivative {
            c: [0.0, 0.0, c122, 0.0],
        })
    }
}

/// Circular cylinder of radius `r` and height `h`, thesis ch. 6 c with the parameters renamed so
/// that `x_u x x_v` is outward: `x = (r cos u, r sin u, v)`, `u` in `[0, 2 pi)` (closed),
/// `v` in `[-h/2, h/2]`. `k1 = 1/r` around, `k2 = 0` along the axis; derivatives zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    /// Radius `r > 0`.
    pub radius: f64,
    /// Height `h > 0`.
    pub height: f64,
}

impl Default for Cylinder {
    fn default() -> Self {
        Self {
            radius: 1.0,
            height: 2.0,
        }
    }
}

impl AnalyticSurface for Cylinder {
    fn name(&self) -> &'static str {
        "cylinder"
    }
    fn domain(&self) -> Domain {
        Domain {
            u: [0.0, TAU],
            v: [-0.5 * self.height, 0.5 * self.height],
            closed_u: true,
            closed_v: false,
            pole_v_min: false,
            pole_v_max: false,
        }
    }
    fn position(&self, u: f64, v: f64) -> Point3 {
        Point3::new(self.radius * u.cos(), self.radius * u.sin(), v)
    }
    fn derivatives(&self, u: f64, _v: f64) -> Derivatives {
        let r = self.radius;
        let (su, cu) = (u.sin(), u.cos());
        Derivatives {
            xu: Vec3::new(-su, cu, 0.0) * r,
            xv: Vec3::z(),
            xuu: Vec3::new(-cu, -su, 0.0) * r,
            xuv: Vec3::zeros(),
            xvv: Vec3::zeros(),
        }
    }
    fn curvature_derivative(&self, _u: f64, _v: f64) -> Option<CurvatureDerivative> {
        Some(CurvatureDerivative { c: [0.0; 4] })
    }
}

/// Monkey saddle `z = u^3 - 3 u v^2` over `[-w, w]^2` (thesis ch. 6 d), normal up
/// (`x_u x x_v = (-z_u, -z_v, 1)`). `K = -36 (u^2 + v^2) / (1 + 9 (u^2 + v^2)^2)^2`;
/// `H = -27 u (-u^4 + 2 u^2 v^2 + 3 v^4) / (1 + 9 (u^2 + v^2)^2)^{3/2}`: the thesis's formula
/// with the opposite sign, because DESIGN.md §1 takes `II = dn . dx = -n . d^2x` where the
/// thesis (and most textbooks) take `n . d^2x`. `k1 > 0 > k2` away from the flat point at the
/// origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MonkeySaddle {
    /// Half width `w` of the square domain.
    pub half_width: f64,
}

impl Default for MonkeySaddle {
    fn default() -> Self {
        Self { half_width: 1.0 }
    }
}

impl AnalyticSurface for MonkeySaddle {
    fn name(&self) -> &'static str {
        "monkey-saddle"
    }
    fn domain(&self) -> Domain {
        let w = self.half_width;
        Domain {
            u: [-w, w],
            v: [-w, w],
            closed_u: false,
            closed_v: false,
            pole_v_min: false,
            pole_v_max: false,
        }
    }
    fn position(&self, u: f64, v: f64) -> Point3 {
        Point3::new(u, v, u * u * u - 3.0 * u * v * v)
    }
    fn derivatives(&self, u: f64, v: f64) -> Derivatives {
        Derivatives {
            xu: Vec3::new(1.0, 0.0, 3.0 * u * u - 3.0 * v * v),
            xv: Vec3::new(0.0, 1.0, -6.0 * u * v),
            xuu: Vec3::new(0.0, 0.0, 6.0 * u),
            xuv: Vec3::new(0.0, 0.0, -6.0 * v),
            xvv: Vec3::new(0.0, 0.0, -6.0 * u),
        }
    }
}

/// Elliptic cone with semi-axes `a`, `b` at the base and height `h`, thesis ch. 6 e with the
/// parameters swapped so that `x_u x x_v` is outward: `x = (a s cos u, b s sin u, v)` with
/// `s = (h - v) / h`, `u` in `[0, 2 pi)` (closed), `v` in `[0, h]`; the edge `v = h` is the apex
/// (a pole of the parametrisation where the normal and curvature are undefined: `None`).
/// `K = 0`; `H = sqrt(2) a b h^2 (h^2 + a^2 cos^2 u + b^2 sin^2 u) / ((h - v) [2 a^2 b^2 +
/// (a^2 + b^2) h^2 + (b^2 - a^2) h^2 cos 2u]^{3/2})` (the thesis's formula with its `u, v`
/// swapped), positive with outward normals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EllipticCone {
    /// Semi-major axis `a` of the base ellipse.
    pub a: f64,
    /// Semi-minor axis `b` of the base ellipse.
    pub b: f64,
    /// Height `h` (apex at `z = h`).
    pub height: f64,
}

impl Default for EllipticCone {
    fn default() -> Self {
        Self {
            a: 1.0,
            b: 0.5,
            height: 1.5,
        }
    }
}

impl EllipticCone {
    /// The apex `(0, 0, h)`.
    pub fn apex(&self) -> Point3 {
        Point3::new(0.0, 0.0, self.height)
    }
}

impl AnalyticSurface for EllipticCone {
    fn name(&self) -> &'static str {
        "elliptic-cone"
    }
    fn domain(&self) -> Domain {
        Domain {
            u: [0.0, TAU],
            v: [0.0, self.height],
            closed_u: true,
            closed_v: false,
            pole_v_min: false,
            pole_v_max: true,
        }
    }
    fn position(&self, u: f64, v: f64) -> Point3 {
        let s = (self.height - v) / self.height;
        Point3::new(self.a * s * u.cos(), self.b * s * u.sin(), v)
    }
    fn derivatives(&self, u: f64, v: f64) -> Derivatives {
        let (a, b, h) = (self.a, self.b, self.height);
        let s = (h - v) / h;
        let (su, cu) = (u.sin(), u.cos());
        Derivatives {
            xu: Vec3::new(-a * su, b * cu, 0.0) * s,
            xv: Vec3::new(-a * cu / h, -b * su / h, 1.0),
            xuu: Vec3::new(-a * cu, -b * su, 0.0) * s,
            xuv: Vec3::new(a * su / h, -b * cu / h, 0.0),
            xvv: Vec3::zeros(),
        }
    }
}

/// Helicoid `x = (u cos v, u sin v, c v)` (thesis ch. 6 f), `u` in `[-w, w]`, `v` in
/// `[-pi, pi]`, normal along `x_u x x_v = (c sin v, -c cos v, u)`. Minimal: `H = 0`,
/// `K = -c^2 / (c^2 + u^2)^2`, so `k1 = -k2 = c / (c^2 + u^2)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Helicoid {
    /// Pitch parameter `c` (the rise per radian).
    pub pitch: f64,
    /// Half width `w` of the `u` range.
    pub half_width: f64,
}

impl Default for Helicoid {
    fn default() -> Self {
        Self {
            pitch: 0.5,
            half_width: 1.0,
        }
    }
}

impl AnalyticSurface for Helicoid {
    fn name(&self) -> &'static str {
        "helicoid"
    }
    fn domain(&self) -> Domain {
        Domain {
            u: [-self.half_width, self.half_width],
            v: [-PI, PI],
            closed_u: false,
            closed_v: false,
            pole_v_min: false,
            pole_v_max: false,
        }
    }
    fn position(&self, u: f64, v: f64) -> Point3 {
        Point3::new(u * v.cos(), u * v.sin(), self.pitch * v)
    }
    fn derivatives(&self, u: f64, v: f64) -> Derivatives {
        let (sv, cv) = (v.sin(), v.cos());
        Derivatives {
            xu: Vec3::new(cv, sv, 0.0),
            xv: Vec3::new(-u * sv, u * cv, self.pitch),
            xuu: Vec3::zeros(),
            xuv: Vec3::new(-sv, cv, 0.0),
            xvv: Vec3::new(-u * cv, -u * sv, 0.0),
        }
    }
}

// ---------------------------------------------------------------------------------------------

/// The six test surfaces of thesis ch. 6, by name, for the CLI and the benches.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SurfaceKind {
    /// [`Sphere`].
    Sphere,
    /// [`Torus`].
    Torus,
    /// [`Cylinder`].
    Cylinder,
    /// [`MonkeySaddle`].
    MonkeySaddle,
    /// [`EllipticCone`].
    EllipticCone,
    /// [`Helicoid`].
    Helicoid,
}

impl SurfaceKind {
    /// All six, in the thesis's order.
    pub const ALL: [SurfaceKind; 6] = [
        SurfaceKind::Sphere,
        SurfaceKind::Torus,
        SurfaceKind::Cylinder,
        SurfaceKind::MonkeySaddle,
        SurfaceKind::EllipticCone,
        SurfaceKind::Helicoid,
    ];

    /// The name on the command line: `sphere`, `torus`, `cylinder`, `monkey-saddle`,
    /// `elliptic-cone`, `helicoid`.
    pub fn name(self) -> &'static str {
        match self {
            SurfaceKind::Sphere => "sphere",
            SurfaceKind::Torus => "torus",
            SurfaceKind::Cylinder => "cylinder",
            SurfaceKind::MonkeySaddle => "monkey-saddle",
            SurfaceKind::EllipticCone => "elliptic-cone",
            SurfaceKind::Helicoid => "helicoid",
        }
    }

    /// The surface with its default parameters (sphere R = 1; torus c = 2, a = 1; cylinder
    /// r = 1, h = 2; saddle on `[-1, 1]^2`; cone a = 1, b = 0.5, h = 1.5; helicoid c = 0.5,
    /// `u` in `[-1, 1]`). The thesis does not state its parameters.
    pub fn surface(self) -> Box<dyn AnalyticSurface> {
        match self {
            SurfaceKind::Sphere => Box::new(Sphere::default()),
            SurfaceKind::Torus => Box::new(Torus::default()),
            SurfaceKind::Cylinder => Box::new(Cylinder::default()),
            SurfaceKind::MonkeySaddle => Box::new(MonkeySaddle::default()),
            SurfaceKind::EllipticCone => Box::new(EllipticCone::default()),
            SurfaceKind::Helicoid => Box::new(Helicoid::default()),
        }
    }
}

impl std::fmt::Display for SurfaceKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for SurfaceKind {
    type Err = crate::Error;
    /// Parses a name of [`SurfaceKind::name`] (also accepts `saddle` and `cone`).
    fn from_str(s: &str) -> crate::Result<Self> {
        let s = s.trim().to_ascii_lowercase();
        let alias = match s.as_str() {
            "saddle" | "monkey_saddle" => "monkey-saddle",
            "cone" | "elliptic_cone" => "elliptic-cone",
            other => other,
        };
        SurfaceKind::ALL
            .into_iter()
            .find(|k| k.name() == alias)
            .ok_or_else(|| crate::Error::InvalidParameter {
                name: "surface",
                reason: format!(
                    "unknown surface `{s}` (expected one of sphere, torus, cylinder, \
                     monkey-saddle, elliptic-cone, helicoid)"
                ),
            })
    }
}
