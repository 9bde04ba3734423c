//! The orthographic camera: a view direction from azimuth and elevation, fitted to the
//! bounding sphere of the points.

use crate::geometry::{Point3, Vec3};

/// A viewing direction in degrees. The eye looks at the centre from the unit direction
/// `e = (cos el cos az, cos el sin az, sin el)`: azimuth about the `z` axis from `+x`,
/// elevation above the `xy` plane. `z` is up on the screen unless `|el| = 90`, where `y` is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// Azimuth in degrees.
    pub azimuth: f64,
    /// Elevation in degrees, in `[-90, 90]`.
    pub elevation: f64,
}

impl Default for View {
    /// Azimuth 30, elevation 35: an oblique view from above.
    fn default() -> Self {
        Self {
            azimuth: 30.0,
            elevation: 35.0,
        }
    }
}

impl View {
    /// A view, checking that both angles are finite and the elevation is within `[-90, 90]`.
    pub fn new(azimuth: f64, elevation: f64) -> crate::Result<Self> {
        if !azimuth.is_finite() || !elevation.is_finite() || elevation.abs() > 90.0 {
            return Err(crate::Error::InvalidParameter {
                name: "view",
                reason: format!(
                    "azimuth {azimuth} and elevation {elevation}: both must be finite and the \
                     elevation within [-90, 90] degrees"
                ),
            });
        }
        Ok(Self { azimuth, elevation })
    }

    /// The unit vector from the centre towards the eye, `e`.
    pub fn eye_direction(&self) -> Vec3 {
        let (a, e) = (self.azimuth.to_radians(), self.elevation.to_radians());
        Vec3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin())
    }
}

/// An orthographic projection onto a `width x height` pixel grid.
///
/// With `e` the eye direction, the screen basis is `r = normalize(up x e)` (right) and
/// `u = e x r` (up), where `up = z` (or `y` when `e` is parallel to `z`). A point `p` maps to
/// pixel coordinates `x = w/2 + s r.(p - c)`, `y = h/2 - s u.(p - c)` and depth
/// `z = e.(p - c)` (larger is nearer the eye), where `c` is the centre of the bounding sphere
/// and `s = fill * min(w, h) / (2 R)` scales its radius `R` to the fraction `fill` of the
/// shorter side. Pixel `(i, j)` covers `[i, i + 1) x [j, j + 1)`; its centre is
/// `(i + 1/2, j + 1/2)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Picture width in pixels.
    pub width: usize,
    /// Picture height in pixels.
    pub height: usize,
    /// Centre of the view `c`.
    pub centre: Point3,
    /// Pixels per unit length `s`.
    pub scale: f64,
    /// Unit vector towards the eye `e` (the headlight's direction too).
    pub eye: Vec3,
    /// Screen right `r`.
    pub right: Vec3,
    /// Screen up `u`.
    pub up: Vec3,
}

/// The bounding sphere used to fit the view: the centre of the axis-aligned bounding box and
/// the largest distance from it to a point. It contains every point, is cheap and
/// deterministic, and its radius is at most the box's half-diagonal (not always the smallest
/// enclosing sphere's). Non-finite points are skipped; `None` when no point is finite.
pub fn bounding_sphere(points: &[Point3]) -> Option<(Point3, f64)> {
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    let mut any = false;
    for p in points
        .iter()
        .filter(|p| p.coords.iter().all(|c| c.is_finite()))
    {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
        any = true;
    }
    if !any {
        return None;
    }
    let c = Point3::from((lo + hi) * 0.5);
    let r = points
        .iter()
        .filter(|p| p.coords.iter().all(|c| c.is_finite()))
        .map(|p| (p - c).norm())
        .fold(0.0, f64::max);
    Some((c, r))
}

impl Camera {
    /// The camera looking along `view` at the sphere `(centre, radius)`, which fills the
    /// fraction `fill` (in `(0, 1]`) of the shorter side. A zero radius (a single point) is
    /// treated as radius 1.
    pub fn fit(
        view: View,
        centre: Point3,
        radius: f64,
        width: usize,
        height: usize,
        fill: f64,
    ) -> Self {
        let eye = view.eye_direction();
        let up0 = if eye.z.abs() > 1.0 - 1e-9 {
            Vec3::y()
        } else {
            Vec3::z()
        };
        let right = up0.cross(&eye).normalize();
        let up = eye.cross(&right);
        let radius = if radius > 0.0 && radius.is_finite() {
            radius
        } else {
            1.0
        };
        let scale = fill * width.min(height) as f64 / (2.0 * radius);
        Self {
            width,
            height,
            centre,
            scale,
            eye,
            right,
            up,
        }
    }

    /// Pixel coordinates and depth `(x, y, z)` of `p` (see the type's docs).
    pub fn project(&self, p: &Point3) -> [f64; 3] {
        let d = p - self.centre;
        [
            self.width as f64 / 2.0 + self.scale * self.right.dot(&d),
            self.height as f64 / 2.0 - self.scale * self.up.dot(&d),
            self.eye.dot(&d),
        ]
    }

    /// The screen displacement in pixels `(dx, dy)` of a world vector `v` (no depth).
    pub fn project_vector(&self, v: &Vec3) -> [f64; 2] {
        [self.scale * self.right.dot(v), -self.scale * self.up.dot(v)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_basis_is_orthonormal_and_right_handed() {
        for (az, el) in [(0.0, 0.0), (30.0, 35.0), (-120.0, -60.0), (10.0, 90.0)] {
            let c = Camera::fit(
                View::new(az, el).unwrap(),
                Point3::origin(),
                1.0,
                64,
                32,
                0.9,
            );
            for (a, b) in [(c.eye, c.right), (c.eye, c.up), (c.right, c.up)] {
                assert!(a.dot(&b).abs() < 1e-12);
            }
            // r x u = e: the screen is seen from the eye's side
            assert!((c.right.cross(&c.up) - c.eye).norm() < 1e-12);
        }
    }

    #[test]
    fn the_bounding_sphere_fills_the_shorter_side() {
        let pts = [Point3::new(-1.0, 0.0, 0.0), Point3::new(3.0, 0.0, 0.0)];
        let (c, r) = bounding_sphere(&pts).unwrap();
        assert_eq!((c, r), (Point3::new(1.0, 0.0, 0.0), 2.0));
        // looking down -y (azimuth -90): +x is to the right
        let cam = Camera::fit(View::new(-90.0, 0.0).unwrap(), c, r, 100, 50, 1.0);
        let [x0, y0, _] = cam.project(&pts[0]);
        let [x1, _, _] = cam.project(&pts[1]);
        assert!((x0 - 25.0).abs() < 1e-9 && (x1 - 75.0).abs() < 1e-9 && (y0 - 25.0).abs() < 1e-9);
        assert!(View::new(0.0, 91.0).is_err() && View::new(f64::NAN, 0.0).is_err());
    }
}
