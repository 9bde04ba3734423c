//! Goldfeather and Interrante 2004: cubic height-field fit with positions and normals.

use nalgebra::{SMatrix, SVector};

use super::common::{field, gather, mesh_of, solve_spd, Marks};
use crate::curvature::{CurvatureEstimator, Surface};
use crate::field::{CurvatureField, ShapeOperator, Status};
use crate::geometry::MeshGeometry;
use crate::{Error, Result};

/// J. Goldfeather, V. Interrante, "A novel cubic-order algorithm for approximating principal
/// direction vectors", ACM Transactions on Graphics 23(1), 2004 (thesis §3.1.2).
///
/// In the vertex frame `(u, v, n)` every neighbour `j` of the `rings`-ring (default 2, as the
/// thesis ran it) has local position `(x, y, z)` and unit normal `(a, b, c)`. The height field
///
/// ```text
///   z = A/2 x^2 + B x y + C/2 y^2 + D x^3 + E x^2 y + F x y^2 + G y^3
/// ```
///
/// is fitted by linear least squares to three equations per neighbour (their §3): the
/// position `z`, and the two slopes the normal gives, `z_x = -a/c`, `z_y = -b/c` (a surface
/// `z = f(x, y)` has normal `(-f_x, -f_y, 1)` up to length). Neighbours whose normal faces away
/// (`c <= 0`) give their position equation only. Coordinates are divided by the mean neighbour
/// distance before the fit, for conditioning (the result is unchanged in exact arithmetic).
///
/// **Sign.** With the normal `n` along `+z`, the normal field is `(-f_x, -f_y, 1)` to first
/// order, so DESIGN.md §1's shape operator is `S = -[[A, B], [B, C]]`; a sphere of radius `R`
/// with outward normals has `z ~ -(x^2 + y^2) / (2R)`, `A = C = -1/R`, `S = I / R`.
///
/// **Fallback.** With fewer than 3 neighbours, or where the 7-term normal system is singular
/// or ill-conditioned (ratio of its extreme eigenvalues below `1e-12`), the quadratic terms
/// alone (`A, B, C`, same three equations) are fitted and the vertex gets
/// [`Status::Fallback`]; if that fails too, [`Status::InsufficientNeighbours`].
///
/// ```
/// use curvest::curvature::baselines::CubicFit;
/// assert_eq!(CubicFit::default().rings, 2);
/// assert!(CubicFit::default().with_rings(0).is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CubicFit {
    /// Neighbourhood size in rings; default 2.
    pub rings: usize,
}

impl Default for CubicFit {
    fn default() -> Self {
        Self { rings: 2 }
    }
}

impl CubicFit {
    /// The default (2-ring).
    pub fn new() -> Self {
        Self::default()
    }

    /// Sets the neighbourhood size in rings (at least 1).
    pub fn with_rings(mut self, rings: usize) -> Result<Self> {
        if rings == 0 {
            return Err(Error::InvalidParameter {
                name: "rings",
                reason: "must be at least 1".into(),
            });
        }
        self.rings = rings;
        Ok(self)
    }
}

struct Scratch {
    marks: Marks,
    ring: Vec<u32>,
}

type Fit = std::result::Result<(crate::field::PrincipalCurvatures, bool), Status>;

fn vertex(g: &MeshGeometry<'_>, rings: usize, v: usize, s: &mut Scratch) -> Fit {
    let fr = g.frame(v).ok_or(Status::NoNormal)?;
    s.marks.next();
    let stamp = s.marks.stamp();
    g.topology
        .k_ring_into(v as u32, rings, s.marks.buffer(), stamp, &mut s.ring);
    let p = g.mesh.positions[v];
    let nb = &s.ring[1..];
    if nb.is_empty() {
        return Err(Status::InsufficientNeighbours);
    }
    let h = nb
        .iter()
        .map(|&j| (g.mesh.positions[j as usize] - p).norm())
        .sum::<f64>()
        / nb.len() as f64;
    if !(h > 0.0 && h.is_finite()) {
        return Err(Status::InsufficientNeighbours);
    }
    let mut m7 = SMatrix::<f64, 7, 7>::zeros();
    let mut r7 = SVector::<f64, 7>::zeros();
    for &j in nb {
        let q = fr.local(&(g.mesh.positions[j as usize] - p)) / h;
        let nl = fr.local(&g.vertex_normals[j as usize]);
        let (x, y, z) = (q.x, q.y, q.z);
        let mut add = |row: [f64; 7], rhs: f64| {
            let row = SVector::<f64, 7>::from(row);
            m7 += row * row.transpose();
            r7 += row * rhs;
        };
        add(
            [
                0.5 * x * x,
                x * y,
                0.5 * y * y,
                x * x * x,
                x * x * y,
                x * y * y,
                y * y * y,
            ],
            z,
        );
        if nl.z > 0.0 {
            add(
                [x, y, 0.0, 3.0 * x * x, 2.0 * x * y, y * y, 0.0],
                -nl.x / nl.z,
            );
            add(
                [0.0, x, y, 0.0, x * x, 2.0 * x * y, 3.0 * y * y],
                -nl.y / nl.z,
            );
        }
    }
    let cubic = if nb.len() >= 3 {
        solve_spd(&m7, &r7, 1e-12).map(|x| (x[0], x[1], x[2]))
    } else {
        None
    };
    let (abc, ok) = match cubic {
        Some(abc) => (abc, true),
        None => {
            let m3 = m7.fixed_view::<3, 3>(0, 0).into_owned();
            let r3 = r7.fixed_rows::<3>(0).into_owned();
            let x = solve_spd(&m3, &r3, 1e-12).ok_or(Status::InsufficientNeighbours)?;
            ((x[0], x[1], x[2]), false)
        }
    };
    // undo the scaling: second derivatives scale by 1/h
    let s_op = ShapeOperator::new(fr, -abc.0 / h, -abc.1 / h, -abc.2 / h);
    Ok((s_op.principal(), ok))
}

impl CurvatureEstimator for CubicFit {
    fn name(&self) -> &str {
        "cubic-fit"
    }

    fn estimate(&self, surface: Surface<'_>) -> Result<CurvatureField> {
        let g = mesh_of(&surface, self.name())?;
        if self.rings == 0 {
            return Err(Error::InvalidParameter {
                name: "rings",
                reason: "must be at least 1".into(),
            });
        }
        let nv = g.vertex_count();
        let res = gather(
            nv,
            || Scratch {
                marks: Marks::new(nv),
                ring: Vec::new(),
            },
            |s, v| vertex(g, self.rings, v, s),
        );
        let mut out = field(res.iter().map(|r| r.map(|x| x.0)).collect());
        for (st, r) in out.status.iter_mut().zip(&res) {
            if *st == Status::Ok && matches!(r, Ok((_, false))) {
                *st = Status::Fallback;
            }
        }
        Ok(out)
    }
}
