//! Small meshes for the tests of the neighbourhood and sampling stages.

use crate::geometry::{Point3, TriMesh, Vec3};

/// A regular triangular (equilateral) grid of `nx x ny` vertices with spacing `l` in the plane
/// `z = 0`, faces counter-clockwise seen from `+z`. Vertex `(i, j)` has index `j * nx + i` and
/// sits at `((i + j / 2) l, j sqrt(3)/2 l, 0)`; interior vertices have valence 6.
pub fn hex_grid(nx: usize, ny: usize, l: f64) -> TriMesh {
    let h = 3f64.sqrt() / 2.0;
    let mut p = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            p.push(Point3::new(
                (i as f64 + 0.5 * j as f64) * l,
                j as f64 * h * l,
                0.0,
            ));
        }
    }
    let id = |i: usize, j: usize| (j * nx + i) as u32;
    let mut t = Vec::with_capacity(2 * nx * ny);
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            t.push([id(i, j), id(i + 1, j), id(i, j + 1)]);
            t.push([id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    TriMesh::new(p, t).unwrap()
}

/// A latitude-longitude sphere of radius `r` centred at `c`, outward counter-clockwise faces,
/// with `n_lat` rings between the poles and `n_lon` vertices per ring.
pub fn uv_sphere(c: Point3, r: f64, n_lat: usize, n_lon: usize) -> TriMesh {
    use std::f64::consts::PI;
    let mut p = vec![c + Vec3::z() * r];
    for a in 1..=n_lat {
        let th = PI * a as f64 / (n_lat + 1) as f64;
        for b in 0..n_lon {
            let ph = 2.0 * PI * b as f64 / n_lon as f64;
            p.push(c + Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()) * r);
        }
    }
    p.push(c - Vec3::z() * r);
    let south = (p.len() - 1) as u32;
    let ring = |a: usize, b: usize| (1 + a * n_lon + b % n_lon) as u32;
    let mut t = Vec::new();
    for b in 0..n_lon {
        t.push([0, ring(0, b), ring(0, b + 1)]);
        t.push([south, ring(n_lat - 1, b + 1), ring(n_lat - 1, b)]);
    }
    for a in 0..n_lat - 1 {
        for b in 0..n_lon {
            t.push([ring(a, b), ring(a + 1, b), ring(a + 1, b + 1)]);
            t.push([ring(a, b), ring(a + 1, b + 1), ring(a, b + 1)]);
        }
    }
    TriMesh::new(p, t).unwrap()
}

#[test]
fn test_meshes_are_outward() {
    let m = uv_sphere(Point3::new(1.0, 2.0, 3.0), 2.0, 8, 12);
    for f in 0..m.face_count() {
        let [a, b, c] = m.corners(f);
        let centroid = Point3::from((a.coords + b.coords + c.coords) / 3.0);
        assert!(
            m.face_cross(f)
                .dot(&(centroid - Point3::new(1.0, 2.0, 3.0)))
                > 0.0
        );
    }
    let g = hex_grid(4, 3, 1.0);
    for f in 0..g.face_count() {
        assert!(g.face_cross(f).z > 0.0);
    }
}
