//! The scalar quantities a picture can be coloured by, computed from the principal
//! curvatures.

use crate::field::{CurvatureField, PrincipalCurvatures};

/// A scalar per vertex derived from `k1 >= k2` (DESIGN.md §1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// Mean curvature `H = (k1 + k2) / 2`, in 1/length.
    Mean,
    /// Gaussian curvature `K = k1 k2`, in 1/length^2.
    Gauss,
    /// The larger principal curvature `k1`, in 1/length.
    K1,
    /// The smaller principal curvature `k2`, in 1/length.
    K2,
    /// Curvedness `C = sqrt((k1^2 + k2^2) / 2)` (J. Koenderink and A. van Doorn, "Surface shape
    /// and curvature scales", Image and Vision Computing 10(8), 1992), in 1/length; never
    /// negative.
    Curvedness,
    /// Shape index `S = (2 / pi) atan((k1 + k2) / (k1 - k2))` (Koenderink and van Doorn 1992,
    /// written for `k1 >= k2`), dimensionless in `[-1, 1]`: +1 a cap bending away from the
    /// normal (a sphere with outward normals), 0 a symmetric saddle, -1 a cup; at umbilics
    /// (`k1 = k2`) it is `sign(H)`, and undefined (no value) on a flat point.
    ShapeIndex,
}

impl Quantity {
    /// Every quantity, in the order of the command line's list.
    pub const ALL: [Quantity; 6] = [
        Quantity::Mean,
        Quantity::Gauss,
        Quantity::K1,
        Quantity::K2,
        Quantity::Curvedness,
        Quantity::ShapeIndex,
    ];

    /// The command-line name (`mean`, `gauss`, `k1`, `k2`, `curvedness`, `shape-index`).
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Mean => "mean",
            Quantity::Gauss => "gauss",
            Quantity::K1 => "k1",
            Quantity::K2 => "k2",
            Quantity::Curvedness => "curvedness",
            Quantity::ShapeIndex => "shape-index",
        }
    }

    /// The label drawn above the colour bar, with the unit.
    pub fn label(self) -> &'static str {
        match self {
            Quantity::Mean => "H (1/length)",
            Quantity::Gauss => "K (1/length^2)",
            Quantity::K1 => "k1 (1/length)",
            Quantity::K2 => "k2 (1/length)",
            Quantity::Curvedness => "C (1/length)",
            Quantity::ShapeIndex => "shape index",
        }
    }

    /// Whether the quantity takes both signs (curvedness does not).
    pub fn signed(self) -> bool {
        self != Quantity::Curvedness
    }

    /// The quantity at principal curvatures `k1 >= k2`; `None` for the shape index of a flat
    /// point or any non-finite result.
    pub fn of(self, k1: f64, k2: f64) -> Option<f64> {
        let v = match self {
            Quantity::Mean => 0.5 * (k1 + k2),
            Quantity::Gauss => k1 * k2,
            Quantity::K1 => k1,
            Quantity::K2 => k2,
            Quantity::Curvedness => ((k1 * k1 + k2 * k2) / 2.0).sqrt(),
            Quantity::ShapeIndex => {
                let (s, d) = (k1 + k2, k1 - k2);
                if s == 0.0 && d == 0.0 {
                    return None;
                }
                std::f64::consts::FRAC_2_PI * s.atan2(d)
            }
        };
        v.is_finite().then_some(v)
    }

    /// The quantity of one vertex's principal curvatures.
    pub fn of_curvatures(self, p: &PrincipalCurvatures) -> Option<f64> {
        self.of(p.k1, p.k2)
    }

    /// One value per vertex of `field`, `None` where it has no estimate.
    pub fn values(self, field: &CurvatureField) -> Vec<Option<f64>> {
        field
            .values
            .iter()
            .map(|v| v.as_ref().and_then(|p| self.of_curvatures(p)))
            .collect()
    }
}

impl std::str::FromStr for Quantity {
    type Err = crate::Error;

    fn from_str(s: &str) -> crate::Result<Self> {
        Quantity::ALL
            .into_iter()
            .find(|q| q.name() == s)
            .ok_or_else(|| crate::Error::InvalidParameter {
                name: "quantity",
                reason: format!(
                    "`{s}` is not one of {}",
                    Quantity::ALL.map(|q| q.name()).join(", ")
                ),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantities_of_a_sphere_a_cylinder_and_a_saddle() {
        // sphere of radius 2 (outward normals): k1 = k2 = 1/2
        assert_eq!(Quantity::Mean.of(0.5, 0.5), Some(0.5));
        assert_eq!(Quantity::Gauss.of(0.5, 0.5), Some(0.25));
        assert_eq!(Quantity::ShapeIndex.of(0.5, 0.5), Some(1.0));
        assert_eq!(Quantity::Curvedness.of(0.5, 0.5), Some(0.5));
        // cylinder of radius 1: shape index 1/2 (a ridge)
        assert!((Quantity::ShapeIndex.of(1.0, 0.0).unwrap() - 0.5).abs() < 1e-15);
        // symmetric saddle: 0; cup: -1; flat: none
        assert_eq!(Quantity::ShapeIndex.of(1.0, -1.0), Some(0.0));
        assert_eq!(Quantity::ShapeIndex.of(-1.0, -1.0), Some(-1.0));
        assert_eq!(Quantity::ShapeIndex.of(0.0, 0.0), None);
        assert_eq!(
            "shape-index".parse::<Quantity>().unwrap(),
            Quantity::ShapeIndex
        );
        assert!("nope".parse::<Quantity>().is_err());
    }
}
