//! The rasteriser against a committed picture and itself: a small shaded sphere coloured by
//! height, compared with tests/fixtures/render-sphere-64.png, and the same bytes twice.
//!
//! Regenerate the fixture (after a deliberate change of the pictures) with
//! `CURVEST_BLESS=1 cargo test --test render_golden`, and look at it before committing.

use curvest::render::{render, ColourScale, Geometry, Image, SceneOptions, Shading, View};
use curvest::synthetic::icosphere;

const FIXTURE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/render-sphere-64.png"
);

/// An icosphere (level 2, 162 vertices, radius 1) coloured by `z` on `[-1, 1]`, seen from
/// azimuth 20, elevation 25, 64 x 64 pixels, Gouraud shading, 2x supersampling.
fn picture() -> Image {
    let sphere = icosphere(2, 1.0).unwrap();
    let values: Vec<Option<f64>> = sphere.mesh.positions.iter().map(|p| Some(p.z)).collect();
    let scale = ColourScale::new(-1.0, 1.0).unwrap();
    let options = SceneOptions::default()
        .with_size(64, 64)
        .unwrap()
        .with_view(View::new(20.0, 25.0).unwrap())
        .with_shading(Shading::Gouraud);
    let geometry = Geometry::Mesh {
        mesh: &sphere.mesh,
        normals: None,
    };
    render(geometry, &values, &scale, None, &options).unwrap()
}

#[test]
fn the_same_input_gives_the_same_bytes() {
    assert_eq!(picture().to_png(), picture().to_png());
}

#[test]
fn the_sphere_matches_the_committed_picture() {
    let img = picture();
    if std::env::var_os("CURVEST_BLESS").is_some() {
        std::fs::write(FIXTURE, img.to_png()).unwrap();
    }
    let golden = Image::from_png(&std::fs::read(FIXTURE).expect("the fixture exists")).unwrap();
    assert_eq!((golden.width, golden.height), (img.width, img.height));
    // Tolerance. Every step is deterministic f64 arithmetic, but the view's sin and cos, and
    // the normalisations, come from the platform's libm, which may differ in the last bit. In
    // the interior of the picture such a difference moves a channel across a rounding
    // boundary at most twice (once in the shading's rounding to 8 bits, once in the box
    // filter's mean), so a channel may differ by 2. A pixel whose sub-sample centre lies
    // within rounding of a silhouette edge can flip between surface and background: that
    // changes at most one of its 4 sub-samples, i.e. a quarter of the channel range (64);
    // such pixels lie on the outline (about pi x 59 = 185 pixels of the disc of diameter 59),
    // and we allow 5% of them (10 pixels) to differ by more than 2, never by more than 64.
    let mut beyond = 0;
    for (k, (a, b)) in img.pixels.iter().zip(&golden.pixels).enumerate() {
        let d = a
            .iter()
            .zip(b)
            .map(|(x, y)| (*x as i32 - *y as i32).abs())
            .max()
            .unwrap();
        assert!(d <= 64, "pixel {k}: {a:?} against {b:?}");
        if d > 2 {
            beyond += 1;
        }
    }
    assert!(beyond <= 10, "{beyond} pixels differ by more than 2");
    // and the picture is the sphere: background in the corners, the map's ends at the poles'
    // sides (z = +1 red at the top, -1 blue at the bottom, shaded)
    assert_eq!(img.get(0, 0), [255; 3]);
    let top = img.get(32, 8);
    let bottom = img.get(32, 56);
    assert!(
        top[0] > top[2] && bottom[2] > bottom[0],
        "{top:?} {bottom:?}"
    );
}
