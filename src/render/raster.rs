//! Scan conversion: triangles, camera-facing discs and thick segments, sampled at pixel
//! centres and depth-tested in a [`DepthBuffer`].
//!
//! A primitive covers pixel `(i, j)` when the pixel's centre `(i + 1/2, j + 1/2)` lies inside
//! it. For a triangle with screen vertices `a, b, c` the edge functions
//! `E_ab(p) = (b - a) x (p - a)` (the 2D cross product) give the barycentric weights
//! `w_a = E_bc(p) / E_ab(c)`, `w_b = E_ca(p) / E_ab(c)`, `w_c = E_ab(p) / E_ab(c)`; the centre is
//! inside when all three are `>= 0`. A centre exactly on an edge belongs to one side only (a
//! tie rule: the edge is owned when its direction `(dx, dy)`, taken in the order that makes
//! `E_ab(c)` positive, has `dy > 0`, or `dy = 0` and `dx < 0`); a shared edge is traversed in
//! opposite directions by its two triangles, so exactly one of them owns it and no pixel is
//! drawn twice or left out along a shared edge.

/// Depth per pixel: the largest `z` (nearest the eye, see [`crate::render::Camera`]) drawn so
/// far; `-inf` where nothing is.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthBuffer {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// `width * height` depths, row-major.
    pub depth: Vec<f64>,
}

impl DepthBuffer {
    /// An empty buffer (all `-inf`).
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            depth: vec![f64::NEG_INFINITY; width * height],
        }
    }

    /// Whether a fragment at depth `z` is nearer than what pixel `(x, y)` holds; if so it is
    /// stored. Ties keep the first fragment (the draw order decides, deterministically).
    pub fn test_and_set(&mut self, x: usize, y: usize, z: f64) -> bool {
        let d = &mut self.depth[y * self.width + x];
        if z > *d {
            *d = z;
            true
        } else {
            false
        }
    }

    /// The depth at `(x, y)`.
    pub fn get(&self, x: usize, y: usize) -> f64 {
        self.depth[y * self.width + x]
    }
}

/// Whether an edge with direction `(dx, dy)` owns the pixel centres lying exactly on it (see
/// the module docs).
fn owns_edge(dx: f64, dy: f64) -> bool {
    dy > 0.0 || (dy == 0.0 && dx < 0.0)
}

/// The pixel index range whose centres lie in `[lo, hi]`, clipped to `[0, n)`.
fn centre_range(lo: f64, hi: f64, n: usize) -> std::ops::Range<usize> {
    let first = (lo - 0.5).ceil().max(0.0);
    let last = (hi - 0.5).floor().min(n as f64 - 1.0);
    if first.is_nan() || last.is_nan() || first > last {
        return 0..0;
    }
    first as usize..last as usize + 1
}

/// Calls `fragment(x, y, [w_a, w_b, w_c])` for every pixel of a `width x height` grid whose
/// centre the triangle `v` (screen `x`, `y`; the third coordinate is ignored) covers, with the
/// barycentric weights of that centre. Degenerate (zero-area) or non-finite triangles cover
/// nothing. Both windings are drawn.
pub fn triangle(
    v: [[f64; 3]; 3],
    width: usize,
    height: usize,
    mut fragment: impl FnMut(usize, usize, [f64; 3]),
) {
    if v.iter().flatten().any(|c| !c.is_finite()) {
        return;
    }
    let cross = |a: [f64; 3], b: [f64; 3], px: f64, py: f64| {
        (b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0])
    };
    let [mut a, mut b, c] = v;
    let mut swapped = false;
    let mut area = cross(a, b, c[0], c[1]);
    if area == 0.0 {
        return;
    }
    if area < 0.0 {
        std::mem::swap(&mut a, &mut b);
        swapped = true;
        area = -area;
    }
    // edges opposite a, b, c: b->c, c->a, a->b
    let own = [
        owns_edge(c[0] - b[0], c[1] - b[1]),
        owns_edge(a[0] - c[0], a[1] - c[1]),
        owns_edge(b[0] - a[0], b[1] - a[1]),
    ];
    let xs = centre_range(a[0].min(b[0]).min(c[0]), a[0].max(b[0]).max(c[0]), width);
    let ys = centre_range(a[1].min(b[1]).min(c[1]), a[1].max(b[1]).max(c[1]), height);
    for y in ys {
        let py = y as f64 + 0.5;
        for x in xs.clone() {
            let px = x as f64 + 0.5;
            let e = [
                cross(b, c, px, py),
                cross(c, a, px, py),
                cross(a, b, px, py),
            ];
            let inside = (0..3).all(|k| e[k] > 0.0 || (e[k] == 0.0 && own[k]));
            if inside {
                let w = [e[0] / area, e[1] / area, e[2] / area];
                fragment(x, y, if swapped { [w[1], w[0], w[2]] } else { w });
            }
        }
    }
}

/// Calls `fragment(x, y)` for every pixel whose centre lies within distance `radius` (pixels)
/// of the screen point `(cx, cy)`: a disc facing the camera.
pub fn disc(
    cx: f64,
    cy: f64,
    radius: f64,
    width: usize,
    height: usize,
    mut fragment: impl FnMut(usize, usize),
) {
    if !(cx.is_finite() && cy.is_finite() && radius > 0.0) {
        return;
    }
    let r2 = radius * radius;
    for y in centre_range(cy - radius, cy + radius, height) {
        let dy = y as f64 + 0.5 - cy;
        for x in centre_range(cx - radius, cx + radius, width) {
            let dx = x as f64 + 0.5 - cx;
            if dx * dx + dy * dy <= r2 {
                fragment(x, y);
            }
        }
    }
}

/// Calls `fragment(x, y, t)` for every pixel whose centre lies in the rectangle of width
/// `thickness` (pixels) around the screen segment `p0 -> p1`, with `t` in `[0, 1]` the
/// position of the centre's projection along the segment (to interpolate depth). Drawn as two
/// triangles with [`triangle`].
pub fn segment(
    p0: [f64; 2],
    p1: [f64; 2],
    thickness: f64,
    width: usize,
    height: usize,
    mut fragment: impl FnMut(usize, usize, f64),
) {
    let (dx, dy) = (p1[0] - p0[0], p1[1] - p0[1]);
    let len = (dx * dx + dy * dy).sqrt();
    if !(len > 0.0 && len.is_finite()) {
        return;
    }
    let (nx, ny) = (-dy / len * thickness / 2.0, dx / len * thickness / 2.0);
    let q = [
        [p0[0] + nx, p0[1] + ny, 0.0],
        [p1[0] + nx, p1[1] + ny, 1.0],
        [p1[0] - nx, p1[1] - ny, 1.0],
        [p0[0] - nx, p0[1] - ny, 0.0],
    ];
    for tri in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
        triangle(tri, width, height, |x, y, w| {
            let t = w[0] * tri[0][2] + w[1] * tri[1][2] + w[2] * tri[2][2];
            fragment(x, y, t.clamp(0.0, 1.0));
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Counts the fragments of the two triangles of the square with corners `(x0, y0)` and
    /// side `l`, rotated by `theta` about its centre.
    fn square_fragments(x0: f64, y0: f64, l: f64, theta: f64, n: usize) -> (usize, Vec<u32>) {
        let (c, s) = (theta.cos(), theta.sin());
        let (mx, my) = (x0 + l / 2.0, y0 + l / 2.0);
        let corner = |u: f64, v: f64| {
            let (du, dv) = ((u - 0.5) * l, (v - 0.5) * l);
            [mx + c * du - s * dv, my + s * du + c * dv, 0.0]
        };
        let q = [
            corner(0., 0.),
            corner(1., 0.),
            corner(1., 1.),
            corner(0., 1.),
        ];
        let mut hits = vec![0u32; n * n];
        let mut count = 0;
        for tri in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
            triangle(tri, n, n, |x, y, _| {
                hits[y * n + x] += 1;
                count += 1;
            });
        }
        (count, hits)
    }

    #[test]
    fn a_square_covers_its_area_up_to_its_boundary_pixels() {
        // A pixel is miscounted only if its unit square straddles the boundary (otherwise it
        // is wholly inside or outside and its centre with it), and each such pixel errs by at
        // most 1 against the area. A segment of length l at angle theta crosses at most
        // l (|cos theta| + |sin theta|) + 3 pixel squares (the one it starts in, plus one per
        // vertical and per horizontal grid line it crosses: at most floor(l |cos|) + 1 and
        // floor(l |sin|) + 1), so |count - l^2| <= 4 (l (|cos| + |sin|) + 3): one pixel row per
        // edge, tilted.
        let n = 96;
        for (i, &(x0, y0, l, theta)) in [
            (10.0, 10.0, 40.0, 0.0),
            (10.3, 11.7, 40.0, 0.0),
            (20.25, 15.5, 37.3, 0.3),
            (18.0, 22.1, 50.0, std::f64::consts::FRAC_PI_4),
            (30.5, 30.5, 12.0, 1.1),
        ]
        .iter()
        .enumerate()
        {
            let (count, hits) = square_fragments(x0, y0, l, theta, n);
            let bound = 4.0 * (l * (theta.cos().abs() + theta.sin().abs()) + 3.0);
            let err = (count as f64 - l * l).abs();
            assert!(
                err <= bound,
                "case {i}: {count} pixels for area {} (bound {bound})",
                l * l
            );
            // the diagonal is shared: no centre is drawn twice
            assert!(
                hits.iter().all(|&h| h <= 1),
                "case {i}: a pixel drawn twice"
            );
        }
    }

    #[test]
    fn an_axis_aligned_square_on_pixel_edges_covers_exactly_its_pixels() {
        // corners on integer coordinates: every centre is at distance 1/2 from the boundary,
        // so the count is exact, and the shared diagonal passes through centres (the tie rule
        // gives each to one triangle)
        let (count, hits) = square_fragments(8.0, 5.0, 20.0, 0.0, 40);
        assert_eq!(count, 400);
        assert!(hits.iter().all(|&h| h <= 1));
        assert_eq!(hits[5 * 40 + 8], 1);
        assert_eq!(hits[24 * 40 + 27], 1);
        assert_eq!(hits[25 * 40 + 27], 0);
    }

    #[test]
    fn barycentric_weights_reproduce_the_pixel_centre() {
        let v = [[2.0, 3.0, 0.0], [30.0, 7.0, 0.0], [9.0, 28.0, 0.0]];
        let mut n = 0;
        triangle(v, 32, 32, |x, y, w| {
            let px = w[0] * v[0][0] + w[1] * v[1][0] + w[2] * v[2][0];
            let py = w[0] * v[0][1] + w[1] * v[1][1] + w[2] * v[2][1];
            assert!((px - (x as f64 + 0.5)).abs() < 1e-9 && (py - (y as f64 + 0.5)).abs() < 1e-9);
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            n += 1;
        });
        // area 0.5 |(28, 4) x (7, 25)| = 0.5 * 672 = 336; by the bound of the square test,
        // each edge errs by at most (|dx| + |dy| + 3) pixels: 35 + 45 + 35 = 115 here
        assert!((n as f64 - 336.0).abs() <= 115.0);
    }

    #[test]
    fn a_disc_covers_about_pi_r_squared() {
        // only pixels straddling the circle err (at most 1 each); a circle of radius r crosses
        // at most 4 (2 r + 1) pixel squares (each quarter arc is monotone in x and y)
        let r: f64 = 9.5;
        let mut n = 0;
        disc(20.2, 19.7, r, 40, 40, |_, _| n += 1);
        let area = std::f64::consts::PI * r * r;
        assert!((n as f64 - area).abs() <= 4.0 * (2.0 * r + 1.0));
    }
}
