//! Drawing one surface: a shaded mesh or point cloud coloured by per-vertex values, with
//! optional principal-direction segments.

use super::camera::{bounding_sphere, Camera, View};
use super::colour::ColourScale;
use super::raster::{self, DepthBuffer};
use super::Image;
use crate::geometry::{normals, NormalWeighting, Point3, TriMesh, Vec3};
use crate::{Error, Result};

/// How the headlight's intensity varies over a triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Shading {
    /// One intensity per triangle, from its face normal.
    Flat,
    /// Intensities at the vertices, from the vertex normals, interpolated linearly (Gouraud).
    #[default]
    Gouraud,
}

/// What to draw.
#[derive(Clone, Copy, Debug)]
pub enum Geometry<'a> {
    /// A triangle mesh, with optional unit vertex normals for the shading (area-weighted ones
    /// are computed when absent).
    Mesh {
        /// The mesh.
        mesh: &'a TriMesh,
        /// One unit normal per vertex, or `None`.
        normals: Option<&'a [Vec3]>,
    },
    /// A point cloud with one unit normal per point (zero where unknown: such points are drawn
    /// unshaded).
    Cloud {
        /// The points.
        positions: &'a [Point3],
        /// One normal per point.
        normals: &'a [Vec3],
    },
}

impl Geometry<'_> {
    /// Number of vertices or points.
    pub fn len(&self) -> usize {
        match self {
            Geometry::Mesh { mesh, .. } => mesh.vertex_count(),
            Geometry::Cloud { positions, .. } => positions.len(),
        }
    }

    /// Whether there is nothing to draw.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The positions.
    pub fn positions(&self) -> &[Point3] {
        match self {
            Geometry::Mesh { mesh, .. } => &mesh.positions,
            Geometry::Cloud { positions, .. } => positions,
        }
    }
}

/// Options of a picture of one surface. Build with `SceneOptions::default()` and the `with_`
/// setters, which validate.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneOptions {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// The viewing direction.
    pub view: View,
    /// Flat or Gouraud shading.
    pub shading: Shading,
    /// The fraction of the shorter side the bounding sphere's diameter fills.
    pub fill: f64,
    /// Background colour.
    pub background: [u8; 3],
    /// Ambient share `a` of the light: a pixel's colour is `albedo (a + (1 - a) |n . e|)`.
    pub ambient: f64,
    /// Supersampling factor `f`: the scene is drawn at `f` times the size and box-filtered
    /// down (anti-aliasing); 1 draws at the final size.
    pub supersample: usize,
    /// Draw principal-direction segments (when the caller gives directions).
    pub directions: bool,
    /// Approximate spacing in (final) pixels between direction segments; each segment is
    /// `0.8` of it long.
    pub direction_spacing: f64,
    /// Splat radius of point clouds in length units; `None`: [`SPLAT_FACTOR`] times the median
    /// distance from a point to its nearest other point.
    pub splat_radius: Option<f64>,
}

impl Default for SceneOptions {
    /// 512 x 512, the default [`View`], Gouraud shading, fill 0.92, white background, ambient
    /// 0.3, supersampling 2, no directions (spacing 14 pixels), automatic splat radius.
    fn default() -> Self {
        Self {
            width: 512,
            height: 512,
            view: View::default(),
            shading: Shading::Gouraud,
            fill: 0.92,
            background: [255; 3],
            ambient: 0.3,
            supersample: 2,
            directions: false,
            direction_spacing: 14.0,
            splat_radius: None,
        }
    }
}

fn invalid(name: &'static str, reason: String) -> Error {
    Error::InvalidParameter { name, reason }
}

impl SceneOptions {
    /// Sets the size (each side 8 to 16384 pixels).
    pub fn with_size(mut self, width: usize, height: usize) -> Result<Self> {
        if !(8..=16384).contains(&width) || !(8..=16384).contains(&height) {
            return Err(invalid(
                "size",
                format!("{width} x {height}: each side must be 8 to 16384 pixels"),
            ));
        }
        self.width = width;
        self.height = height;
        Ok(self)
    }

    /// Sets the view.
    pub fn with_view(mut self, view: View) -> Self {
        self.view = view;
        self
    }

    /// Sets the shading.
    pub fn with_shading(mut self, shading: Shading) -> Self {
        self.shading = shading;
        self
    }

    /// Sets the ambient share (in `[0, 1]`).
    pub fn with_ambient(mut self, ambient: f64) -> Result<Self> {
        if !(0.0..=1.0).contains(&ambient) {
            return Err(invalid("ambient", format!("{ambient} is not in [0, 1]")));
        }
        self.ambient = ambient;
        Ok(self)
    }

    /// Sets the supersampling factor (1 to 4).
    pub fn with_supersample(mut self, factor: usize) -> Result<Self> {
        if !(1..=4).contains(&factor) {
            return Err(invalid("supersample", format!("{factor} is not 1 to 4")));
        }
        self.supersample = factor;
        Ok(self)
    }

    /// Draws principal-direction segments or not.
    pub fn with_directions(mut self, on: bool) -> Self {
        self.directions = on;
        self
    }

    /// Sets the background colour.
    pub fn with_background(mut self, colour: [u8; 3]) -> Self {
        self.background = colour;
        self
    }

    /// Sets the splat radius of point clouds (positive, finite).
    pub fn with_splat_radius(mut self, radius: f64) -> Result<Self> {
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(invalid(
                "splat-radius",
                format!("{radius} must be positive"),
            ));
        }
        self.splat_radius = Some(radius);
        Ok(self)
    }
}

/// The automatic splat radius over the median nearest-neighbour distance `d`. Points spread
/// at random with density `rho` per unit area have a mean nearest-neighbour distance of
/// `1 / (2 sqrt rho)` and leave gaps between discs smaller than about `1 / sqrt rho = 2 d`;
/// on a regular grid of spacing `d` discs of radius `d / sqrt 2` suffice. 1.5 covers random
/// samplings nearly gap-free without blurring a regular one much (discs are depth-tested, so
/// overlap only hides points behind nearer ones).
pub const SPLAT_FACTOR: f64 = 1.5;

/// Principal directions per vertex, `(d1, d2)` unit tangents, `None` where unknown.
pub type Directions<'a> = &'a [Option<(Vec3, Vec3)>];

/// The colour of `d1` segments (the direction of the larger curvature `k1`).
pub const D1_COLOUR: [u8; 3] = [20, 20, 20];
/// The colour of `d2` segments.
pub const D2_COLOUR: [u8; 3] = [140, 140, 140];

/// Shades `albedo` with intensity `i`.
fn shade(albedo: [u8; 3], i: f64) -> [u8; 3] {
    albedo.map(|c| (c as f64 * i).round().clamp(0.0, 255.0) as u8)
}

/// The headlight's intensity for unit normal `n`: `a + (1 - a) |n . e|` (two-sided, so open
/// surfaces seen from behind are lit too); 1 for a zero normal (unshaded).
fn intensity(n: &Vec3, eye: &Vec3, ambient: f64) -> f64 {
    if *n == Vec3::zeros() || !n.iter().all(|c| c.is_finite()) {
        1.0
    } else {
        ambient + (1.0 - ambient) * n.dot(eye).abs().min(1.0)
    }
}

/// The median distance from a point to its nearest other point (0 for fewer than 2 points or
/// all coincident).
fn median_spacing(points: &[Point3]) -> f64 {
    let finite: Vec<Point3> = points
        .iter()
        .filter(|p| p.coords.iter().all(|c| c.is_finite()))
        .copied()
        .collect();
    if finite.len() < 2 {
        return 0.0;
    }
    let Ok(tree) = crate::cloud::KdTree::new(&finite) else {
        return 0.0;
    };
    let mut out = Vec::new();
    let mut d: Vec<f64> = finite
        .iter()
        .map(|p| {
            tree.k_nearest_into(p, 2, &mut out);
            out.get(1).map_or(0.0, |x| x.1)
        })
        .collect();
    let mid = d.len() / 2;
    *d.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// Draws `geometry` coloured by `values` (one per vertex or point; `None` or non-finite values
/// are drawn in [`MISSING`](crate::render::colour::MISSING) grey) on `scale`, lit by a headlight along the view direction.
///
/// The camera is [`Camera::fit`] to the bounding sphere of the finite positions. Each pixel
/// of a triangle interpolates the values of its corners with the barycentric weights of its
/// centre (exact for the affine orthographic projection) and maps the result; a corner
/// without a value makes the pixels nearest to it grey (the nearest corner's value is used
/// when any corner has none). The lighting intensity is flat or Gouraud
/// ([`SceneOptions::shading`]). Clouds are discs of [`SceneOptions::splat_radius`] facing the
/// camera at their centre's depth, lit by their point's normal. With `directions` and
/// [`SceneOptions::directions`], one vertex per `direction_spacing`-pixel cell of the screen
/// (the visible one nearest the cell's centre) gets two segments centred on it along `d1`
/// ([`D1_COLOUR`]) and `d2` ([`D2_COLOUR`]), projected, so that a direction seen obliquely
/// is foreshortened.
///
/// Everything is sequential and in input order: the same input gives the same pixels.
///
/// # Errors
/// [`Error::InvalidParameter`] if `values` or `directions` do not have one entry per vertex,
/// or the cloud's normals one per point; [`Error::InvalidMesh`] if no position is finite.
pub fn render(
    geometry: Geometry<'_>,
    values: &[Option<f64>],
    scale: &ColourScale,
    directions: Option<Directions<'_>>,
    options: &SceneOptions,
) -> Result<Image> {
    let n = geometry.len();
    if values.len() != n {
        return Err(invalid(
            "values",
            format!("{} values for {n} vertices or points", values.len()),
        ));
    }
    if let Some(d) = directions {
        if d.len() != n {
            return Err(invalid(
                "directions",
                format!("{} directions for {n} vertices or points", d.len()),
            ));
        }
    }
    if let Geometry::Cloud { normals, .. } = geometry {
        if normals.len() != n {
            return Err(invalid(
                "normals",
                format!("{} normals for {n} points", normals.len()),
            ));
        }
    }
    let (centre, radius) = bounding_sphere(geometry.positions())
        .ok_or_else(|| Error::InvalidMesh("no vertex has finite coordinates".into()))?;
    let f = options.supersample.max(1);
    let (w, h) = (options.width * f, options.height * f);
    let cam = Camera::fit(options.view, centre, radius, w, h, options.fill);
    let mut img = Image::new(w, h, options.background);
    let mut depth = DepthBuffer::new(w, h);
    let screen: Vec<[f64; 3]> = geometry
        .positions()
        .iter()
        .map(|p| cam.project(p))
        .collect();
    let value = |i: usize| values[i].filter(|v| v.is_finite());
    match geometry {
        Geometry::Mesh {
            mesh,
            normals: given,
        } => {
            let computed;
            let vertex_normals: &[Vec3] = match given {
                Some(v) if v.len() == n => v,
                Some(v) => {
                    return Err(invalid(
                        "normals",
                        format!("{} normals for {n} vertices", v.len()),
                    ))
                }
                None => {
                    computed = normals::vertex_normals(mesh, NormalWeighting::Area);
                    &computed
                }
            };
            let face_normals = normals::face_normals(mesh);
            for (fi, t) in mesh.triangles.iter().enumerate() {
                let idx = t.map(|i| i as usize);
                let light: [f64; 3] = match options.shading {
                    Shading::Flat => [intensity(&face_normals[fi], &cam.eye, options.ambient); 3],
                    Shading::Gouraud => idx.map(|i| {
                        let nv = vertex_normals[i];
                        let nv = if nv == Vec3::zeros() {
                            face_normals[fi]
                        } else {
                            nv
                        };
                        intensity(&nv, &cam.eye, options.ambient)
                    }),
                };
                let vals = idx.map(value);
                let complete = vals.iter().all(Option::is_some);
                let v = idx.map(|i| screen[i]);
                raster::triangle(v, w, h, |x, y, b| {
                    let z = b[0] * v[0][2] + b[1] * v[1][2] + b[2] * v[2][2];
                    if !depth.test_and_set(x, y, z) {
                        return;
                    }
                    let albedo = if complete {
                        let s = b[0] * vals[0].unwrap_or(0.0)
                            + b[1] * vals[1].unwrap_or(0.0)
                            + b[2] * vals[2].unwrap_or(0.0);
                        scale.colour(Some(s))
                    } else {
                        let k = (0..3)
                            .max_by(|&i, &j| b[i].total_cmp(&b[j]).then(j.cmp(&i)))
                            .unwrap_or(0);
                        scale.colour(vals[k])
                    };
                    let i = light[0] * b[0] + light[1] * b[1] + light[2] * b[2];
                    img.pixels[y * w + x] = shade(albedo, i);
                });
            }
        }
        Geometry::Cloud { normals: pn, .. } => {
            let r_world = options
                .splat_radius
                .unwrap_or_else(|| SPLAT_FACTOR * median_spacing(geometry.positions()));
            let r_px = (r_world * cam.scale).max(0.75 * f as f64);
            for (i, s) in screen.iter().enumerate() {
                let albedo = scale.colour(value(i));
                let c = shade(albedo, intensity(&pn[i], &cam.eye, options.ambient));
                raster::disc(s[0], s[1], r_px, w, h, |x, y| {
                    if depth.test_and_set(x, y, s[2]) {
                        img.pixels[y * w + x] = c;
                    }
                });
            }
        }
    }
    if let (Some(dirs), true) = (directions, options.directions) {
        draw_directions(&mut img, &depth, &cam, &screen, dirs, radius, options);
    }
    Ok(if f > 1 { img.downsample(f) } else { img })
}

/// The direction segments of [`render`].
fn draw_directions(
    img: &mut Image,
    depth: &DepthBuffer,
    cam: &Camera,
    screen: &[[f64; 3]],
    dirs: Directions<'_>,
    radius: f64,
    options: &SceneOptions,
) {
    let f = options.supersample.max(1) as f64;
    let cell = (options.direction_spacing * f).max(2.0);
    let (w, h) = (img.width, img.height);
    let (cols, rows) = (
        (w as f64 / cell).ceil() as usize,
        (h as f64 / cell).ceil() as usize,
    );
    // a vertex is visible when its depth is within this of the surface drawn at its pixel:
    // 1% of the bounding sphere's radius, far more than the rounding of interpolated depths
    let tol = 0.01 * radius;
    let mut best: Vec<Option<(f64, usize)>> = vec![None; cols * rows];
    for (i, s) in screen.iter().enumerate() {
        if dirs[i].is_none() || !(s[0] >= 0.0 && s[1] >= 0.0) {
            continue;
        }
        let (px, py) = (s[0] as usize, s[1] as usize);
        if px >= w || py >= h || s[2] < depth.get(px, py) - tol {
            continue;
        }
        let (cx, cy) = ((s[0] / cell) as usize, (s[1] / cell) as usize);
        let (mx, my) = ((cx as f64 + 0.5) * cell, (cy as f64 + 0.5) * cell);
        let d2 = (s[0] - mx).powi(2) + (s[1] - my).powi(2);
        let slot = &mut best[cy * cols + cx];
        if slot.is_none_or(|(b, _)| d2 < b) {
            *slot = Some((d2, i));
        }
    }
    let half = 0.4 * cell / cam.scale; // world half-length: 0.4 cell in pixels face-on
    let thickness = 1.2 * f;
    for &(_, i) in best.iter().flatten() {
        let Some((d1, d2)) = dirs[i] else { continue };
        for (d, colour) in [(d2, D2_COLOUR), (d1, D1_COLOUR)] {
            let [dx, dy] = cam.project_vector(&(d * half));
            let s = screen[i];
            let (p0, p1) = ([s[0] - dx, s[1] - dy], [s[0] + dx, s[1] + dy]);
            raster::segment(p0, p1, thickness, w, h, |x, y, _| {
                // drawn over the surface near the vertex, not over nearer surfaces
                if s[2] >= depth.get(x, y) - tol {
                    img.pixels[y * w + x] = colour;
                }
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::colour::diverging;

    fn quad(z: f64, x0: f64, x1: f64) -> (Vec<Point3>, Vec<[u32; 3]>) {
        (
            vec![
                Point3::new(x0, -1.0, z),
                Point3::new(x1, -1.0, z),
                Point3::new(x1, 1.0, z),
                Point3::new(x0, 1.0, z),
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        )
    }

    /// Looking down the z axis (elevation 90): screen right is +x... up is +y.
    fn top_view(size: usize) -> SceneOptions {
        SceneOptions::default()
            .with_size(size, size)
            .unwrap()
            .with_view(View::new(-90.0, 90.0).unwrap())
            .with_supersample(1)
            .unwrap()
            .with_ambient(0.0)
            .unwrap()
    }

    #[test]
    fn the_nearer_of_two_overlapping_triangles_is_drawn_in_either_order() {
        // a red quad at z = 1 over x in [-1, 0.5], a blue one at z = 0 over x in [-0.5, 1]:
        // seen from above (+z) the overlap is red whatever the draw order. The bounding
        // sphere has centre (0, 0, 0.5) and radius 1.5, so x maps to column
        // 32 + x * 0.92 * 64 / 3: red spans columns 12.4 to 41.8, blue 22.2 to 51.6.
        let scale = ColourScale::new(-1.0, 1.0).unwrap();
        let (red, blue) = ((quad(1.0, -1.0, 0.5), 1.0), (quad(0.0, -0.5, 1.0), -1.0));
        for order in [[&red, &blue], [&blue, &red]] {
            let (mut p, mut t, mut v) = (Vec::new(), Vec::new(), Vec::new());
            for ((pos, tri), value) in order {
                let base = p.len() as u32;
                t.extend(tri.iter().map(|f| f.map(|i| i + base)));
                p.extend(pos.iter().copied());
                v.extend([Some(*value); 4]);
            }
            let mesh = TriMesh::new(p, t).unwrap();
            let geometry = Geometry::Mesh {
                mesh: &mesh,
                normals: None,
            };
            let img = render(geometry, &v, &scale, None, &top_view(64)).unwrap();
            // face-on with ambient 0: intensity |n . e| = 1, the colour is the map's
            let red_first = order[0].1 > 0.0;
            assert_eq!(
                img.get(32, 32),
                diverging(1.0),
                "overlap, red first: {red_first}"
            );
            assert_eq!(
                img.get(50, 32),
                diverging(-1.0),
                "blue only, red first: {red_first}"
            );
            assert_eq!(
                img.get(14, 32),
                diverging(1.0),
                "red only, red first: {red_first}"
            );
            assert_eq!(img.get(5, 32), [255; 3], "background");
        }
    }
}
