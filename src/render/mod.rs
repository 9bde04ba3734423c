//! Pictures of curvature: a deterministic software rasteriser for meshes and point clouds
//! coloured by a per-vertex quantity, with a colour bar, written as PNG (issue 27).
//!
//! No GPU, display or system font is involved: every pixel is computed here, sequentially and
//! in input order, so the same input gives the same bytes.
//!
//! # Projection
//! The camera is orthographic ([`Camera`]). The view direction (towards the eye) is
//! `e = (cos el cos az, cos el sin az, sin el)` for azimuth `az` and elevation `el`
//! ([`View`]); the screen's right and up vectors are `r = normalize(z x e)` and `u = e x r`
//! (with `y` for `z` when looking straight down or up). With `c` the centre and `R` the radius
//! of the points' bounding sphere, a point `p` goes to pixel coordinates
//! `x = w/2 + s r.(p - c)`, `y = h/2 - s u.(p - c)` and depth `z = e.(p - c)`, where
//! `s = fill min(w, h) / (2 R)`; the nearest fragment (largest `z`) wins in a depth buffer.
//! Because the projection is affine, barycentric weights in the picture are those on the
//! triangle, so depth, values and light interpolate exactly.
//!
//! # Rasterisation
//! [`raster`]: a pixel is covered when its centre is inside the primitive, with a tie rule on
//! edges that gives every centre on a shared edge to exactly one triangle. Point clouds are
//! discs facing the camera at their centre's depth (splats). Anti-aliasing is by
//! supersampling: the scene is drawn at `f` times the size and each output pixel is the mean
//! of an `f x f` block.
//!
//! # Shading
//! One headlight along `e`, Lambert's law, two-sided: a pixel's colour is
//! `albedo * (a + (1 - a) |n . e|)` with the ambient share `a` (0.3 by default) and `albedo`
//! the colour map at the pixel's interpolated value ([`colour`]). `n` is the face normal (flat
//! shading) or the intensity is computed at the vertices from their normals and interpolated
//! (Gouraud shading, H. Gouraud, "Continuous shading of curved surfaces", IEEE Transactions
//! on Computers C-20(6), 1971). A surface seen face-on shows the colour bar's colour exactly.
//!
//! # Colour
//! A diverging map symmetric about zero ([`colour::diverging`]: blue negative, white zero,
//! red positive) on a [`ColourScale`] `[lo, hi]` that contains zero, by default the robust
//! `[-m, m]` with `m` the 98th percentile of `|value|`. [`colorbar`] draws the gradient with
//! tick labels and the quantity's name and unit in a built-in bitmap [`font`].
//!
//! ```
//! use curvest::geometry::{Point3, TriMesh};
//! use curvest::render::{render, ColourScale, Geometry, SceneOptions};
//! let mesh = TriMesh::new(
//!     vec![Point3::new(0., 0., 0.), Point3::new(1., 0., 0.), Point3::new(0., 1., 0.)],
//!     vec![[0, 1, 2]],
//! ).unwrap();
//! let values = [Some(-1.0), Some(0.0), Some(1.0)];
//! let scale = ColourScale::new(-1.0, 1.0).unwrap();
//! let options = SceneOptions::default().with_size(64, 64).unwrap();
//! let geometry = Geometry::Mesh { mesh: &mesh, normals: None };
//! let img = render(geometry, &values, &scale, None, &options).unwrap();
//! assert_eq!((img.width, img.height), (64, 64));
//! assert_eq!(img.to_png(), render(geometry, &values, &scale, None, &options).unwrap().to_png());
//! ```

mod camera;
pub mod colorbar;
pub mod colour;
mod figure;
pub mod font;
mod image;
mod quantity;
pub mod raster;
mod scene;

pub use camera::{bounding_sphere, Camera, View};
pub use colour::ColourScale;
pub use figure::{Figure, Panel};
pub use image::Image;
pub use quantity::Quantity;
pub use scene::{
    render, Directions, Geometry, SceneOptions, Shading, D1_COLOUR, D2_COLOUR, SPLAT_FACTOR,
};
