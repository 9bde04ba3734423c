//! Other tools' results in the bench: the bench's meshes written out for them, and their
//! per-vertex values read back as methods, so that every tool is scored by the same metrics on
//! the same vertices.
//!
//! The flow (docs/accuracy-bench.md, "Peers"):
//! 1. [`export_meshes`] writes every mesh of a configuration as `DIR/meshes/KEY.off`, where
//!    `KEY` is [`mesh_key`], a hash of the mesh's coordinates and faces, plus
//!    `DIR/meshes/manifest.csv` (one row per mesh: key, suite, surface, tessellation, faces,
//!    noise, reduction, seed);
//! 2. an outside script (`scripts/peers.py`: libigl, MeshLab) writes `DIR/peers/NAME/KEY.csv`
//!    for each mesh, with the columns `k1,k2` (the output contract's sign convention: a sphere
//!    with outward normals has `k1 = k2 = 1/R`), and optionally `d1x,d1y,d1z,d2x,d2y,d2z`;
//! 3. [`peer_methods`] turns each `DIR/peers/NAME` folder into a [`PeerValues`] estimator named
//!    `NAME`, which the runner treats as any other method: given a mesh, it computes the key and
//!    returns the values of that file.
//!
//! The key is a 64-bit FNV-1a hash (Fowler, Noll, Vo) of the little-endian bytes of every
//! coordinate and face index, in order: the bench rebuilds its meshes deterministically, so the
//! same mesh gets the same key in the export and in the run.

use super::config::BenchConfig;
use super::suites::{clean_mesh, noisy_bench_mesh, plans, tessellation_is_seeded};
use crate::curvature::{CurvatureEstimator, Surface};
use crate::field::{CurvatureField, PrincipalCurvatures, Status};
use crate::geometry::{TriMesh, Vec3};
use crate::{Error, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The key of a mesh: the 64-bit FNV-1a hash of its coordinates' and face indices' bytes, as 16
/// hexadecimal digits.
///
/// ```
/// use curvest::eval::peers::mesh_key;
/// let m = curvest::synthetic::icosphere(1, 1.0).unwrap().mesh;
/// assert_eq!(mesh_key(&m).len(), 16);
/// assert_eq!(mesh_key(&m), mesh_key(&m.clone()));
/// assert_ne!(mesh_key(&m), mesh_key(&m.flipped()));
/// ```
pub fn mesh_key(mesh: &TriMesh) -> String {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    let mut h = OFFSET;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= u64::from(b);
            h = h.wrapping_mul(PRIME);
        }
    };
    for p in &mesh.positions {
        for c in p.iter() {
            eat(&c.to_le_bytes());
        }
    }
    for t in &mesh.triangles {
        for i in t {
            eat(&i.to_le_bytes());
        }
    }
    format!("{h:016x}")
}

fn write_error(path: &Path, e: std::io::Error) -> Error {
    Error::Write(crate::io::WriteError {
        path: path.to_path_buf(),
        error: e,
    })
}

/// Writes `mesh` as an ASCII OFF file, coordinates in Rust's shortest round-trip form (so the
/// file reads back to the same doubles).
fn write_off(path: &Path, mesh: &TriMesh) -> Result<()> {
    let mut s = String::with_capacity(40 * (mesh.vertex_count() + mesh.face_count()));
    let _ = writeln!(s, "OFF\n{} {} 0", mesh.vertex_count(), mesh.face_count());
    for p in &mesh.positions {
        let _ = writeln!(s, "{:?} {:?} {:?}", p.x, p.y, p.z);
    }
    for t in &mesh.triangles {
        let _ = writeln!(s, "3 {} {} {}", t[0], t[1], t[2]);
    }
    std::fs::write(path, s).map_err(|e| write_error(path, e))
}

/// Writes every mesh of `config` (each condition at each of its seeds, built exactly as the
/// runner builds it) as `dir/meshes/KEY.off`, and `dir/meshes/manifest.csv`. Returns the number
/// of meshes written. A mesh that cannot be built is an error (the runner would record it as a
/// failure; an export that skips meshes silently would leave holes in the peers' rows).
pub fn export_meshes(config: &BenchConfig, dir: &Path) -> Result<usize> {
    let (plans, _) = plans(config)?;
    let meshes = dir.join("meshes");
    std::fs::create_dir_all(&meshes).map_err(|e| write_error(&meshes, e))?;
    let mut manifest =
        String::from("key,suite,surface,tessellation,target_faces,noise,reduction,seed\n");
    let mut count = 0;
    for plan in &plans {
        let c = &plan.condition;
        let mut clean = None;
        for &seed in &plan.seeds {
            let mesh_seed = if tessellation_is_seeded(c) { seed } else { 0 };
            if clean.is_none() || tessellation_is_seeded(c) {
                clean = Some(clean_mesh(c, mesh_seed)?);
            }
            let Some(clean_ref) = clean.as_ref() else {
                continue;
            };
            let bench = noisy_bench_mesh(clean_ref, c.noise, seed, config.exclusion_rings)?;
            let key = mesh_key(&bench.mesh);
            write_off(&meshes.join(format!("{key}.off")), &bench.mesh)?;
            let _ = writeln!(
                manifest,
                "{key},{},{},{},{},{},{},{seed}",
                c.suite.name(),
                c.surface,
                c.tessellation,
                c.target_faces,
                c.noise,
                c.reduction
            );
            count += 1;
        }
    }
    let path = meshes.join("manifest.csv");
    std::fs::write(&path, manifest).map_err(|e| write_error(&path, e))?;
    Ok(count)
}

/// A peer tool's precomputed values as a method: `dir/KEY.csv` for each mesh (see the module
/// docs for the columns). A vertex whose `k1` or `k2` is empty or not finite gets no estimate
/// ([`Status::NotFinite`]); a missing file or a malformed one is an error naming the file and
/// the line, which the runner records as that method's failure on that mesh.
#[derive(Clone, Debug)]
pub struct PeerValues {
    name: String,
    dir: PathBuf,
}

impl PeerValues {
    /// A peer named `name` whose files are in `dir`.
    pub fn new(name: impl Into<String>, dir: impl Into<PathBuf>) -> Self {
        Self {
            name: name.into(),
            dir: dir.into(),
        }
    }

    fn bad(path: &Path, line: usize, what: String) -> Error {
        Error::InvalidParameter {
            name: "peers",
            reason: format!("{}:{line}: {what}", path.display()),
        }
    }

    /// Reads `path` for a mesh of `n` vertices.
    fn read(path: &Path, n: usize) -> Result<CurvatureField> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Self::bad(path, 0, format!("cannot read: {e}")))?;
        let mut lines = text.lines();
        let header: Vec<&str> = lines
            .next()
            .ok_or_else(|| Self::bad(path, 1, "empty file".into()))?
            .split(',')
            .map(str::trim)
            .collect();
        let col = |name: &str| header.iter().position(|h| *h == name);
        let (Some(ik1), Some(ik2)) = (col("k1"), col("k2")) else {
            return Err(Self::bad(path, 1, "no `k1` and `k2` columns".into()));
        };
        let dirs: Option<Vec<usize>> = ["d1x", "d1y", "d1z", "d2x", "d2y", "d2z"]
            .iter()
            .map(|c| col(c))
            .collect();
        let mut results = Vec::with_capacity(n);
        for (i, line) in lines.enumerate() {
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            let num = |j: usize| -> Result<Option<f64>> {
                let f = fields.get(j).copied().unwrap_or("");
                if f.is_empty() || f.eq_ignore_ascii_case("nan") {
                    return Ok(None);
                }
                f.parse::<f64>()
                    .map(|x| x.is_finite().then_some(x))
                    .map_err(|_| Self::bad(path, i + 2, format!("`{f}` is not a number")))
            };
            let (k1, k2) = (num(ik1)?, num(ik2)?);
            let (d1, d2) = match &dirs {
                Some(d) => {
                    let v = |a: usize| -> Result<f64> { Ok(num(d[a])?.unwrap_or(0.0)) };
                    (
                        Vec3::new(v(0)?, v(1)?, v(2)?),
                        Vec3::new(v(3)?, v(4)?, v(5)?),
                    )
                }
                None => (Vec3::zeros(), Vec3::zeros()),
            };
            results.push(match (k1, k2) {
                (Some(a), Some(b)) => {
                    // the contract's order: k1 >= k2, directions with them
                    let (k1, k2, d1, d2) = if a >= b {
                        (a, b, d1, d2)
                    } else {
                        (b, a, d2, d1)
                    };
                    Ok(PrincipalCurvatures { k1, k2, d1, d2 })
                }
                _ => Err(Status::NotFinite),
            });
        }
        if results.len() != n {
            return Err(Self::bad(
                path,
                results.len() + 1,
                format!("{} rows for a mesh of {n} vertices", results.len()),
            ));
        }
        Ok(CurvatureField::from_results(results))
    }
}

impl CurvatureEstimator for PeerValues {
    fn name(&self) -> &str {
        &self.name
    }

    fn estimate(&self, surface: Surface<'_>) -> Result<CurvatureField> {
        let Surface::Mesh(geom) = surface else {
            return Err(Error::Unsupported(format!(
                "peer `{}` has values for meshes only",
                self.name
            )));
        };
        let path = self.dir.join(format!("{}.csv", mesh_key(geom.mesh)));
        Self::read(&path, geom.vertex_count())
    }
}

/// One [`PeerValues`] per subfolder of `dir/peers`, named after the folder, in name order.
pub fn peer_methods(dir: &Path) -> Result<Vec<PeerValues>> {
    let root = dir.join("peers");
    let entries = std::fs::read_dir(&root).map_err(|e| Error::InvalidParameter {
        name: "peers",
        reason: format!("{}: {e}", root.display()),
    })?;
    let mut out: Vec<PeerValues> = entries
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .map(|e| PeerValues::new(e.file_name().to_string_lossy(), e.path()))
        .collect();
    out.sort_by(|a, b| a.name.cmp(&b.name));
    if out.is_empty() {
        return Err(Error::InvalidParameter {
            name: "peers",
            reason: format!("{} holds no peer folder", root.display()),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{MeshGeometry, NormalWeighting};

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("curvest-peers-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn values_round_trip_through_a_peer_file() {
        let m = crate::synthetic::icosphere(1, 2.0).unwrap().mesh;
        let dir = tmp("round");
        let mut csv = String::from("k1,k2\n");
        for i in 0..m.vertex_count() {
            // row 0 unestimated, the others with k1 < k2 to check the reordering
            if i == 0 {
                csv.push_str(",\n");
            } else {
                csv.push_str("0.25,0.5\n");
            }
        }
        std::fs::write(dir.join(format!("{}.csv", mesh_key(&m))), csv).unwrap();
        let geom = MeshGeometry::new(&m, NormalWeighting::Area);
        let f = PeerValues::new("p", &dir)
            .estimate(Surface::Mesh(&geom))
            .unwrap();
        assert_eq!(f.status[0], Status::NotFinite);
        let p = f.values[1].unwrap();
        assert_eq!((p.k1, p.k2), (0.5, 0.25));
    }

    #[test]
    fn a_missing_or_short_file_is_an_error_naming_it() {
        let m = crate::synthetic::icosphere(1, 1.0).unwrap().mesh;
        let geom = MeshGeometry::new(&m, NormalWeighting::Area);
        let dir = tmp("bad");
        let e = PeerValues::new("p", &dir)
            .estimate(Surface::Mesh(&geom))
            .unwrap_err();
        assert!(e.to_string().contains(&mesh_key(&m)), "{e}");
        std::fs::write(dir.join(format!("{}.csv", mesh_key(&m))), "k1,k2\n1,1\n").unwrap();
        let e = PeerValues::new("p", &dir)
            .estimate(Surface::Mesh(&geom))
            .unwrap_err();
        assert!(e.to_string().contains("1 rows"), "{e}");
        std::fs::write(dir.join(format!("{}.csv", mesh_key(&m))), "k1,k2\nx,1\n").unwrap();
        let e = PeerValues::new("p", &dir)
            .estimate(Surface::Mesh(&geom))
            .unwrap_err();
        assert!(e.to_string().contains(":2: `x`"), "{e}");
    }

    #[test]
    fn export_writes_every_mesh_and_the_runner_finds_them() {
        let mut config = BenchConfig::quick()
            .with_suites(vec![super::super::SuiteKind::Noise])
            .unwrap()
            .with_surfaces(&[crate::synthetic::SurfaceKind::Sphere])
            .unwrap();
        config.noise_levels = vec![0.0, 0.01];
        config.noise_faces = 200;
        let dir = tmp("export");
        // one clean mesh + two seeds at 1%
        assert_eq!(export_meshes(&config, &dir).unwrap(), 3);
        let manifest = std::fs::read_to_string(dir.join("meshes/manifest.csv")).unwrap();
        assert_eq!(manifest.lines().count(), 4);
        // a peer that returns the exported mesh's own vertex count of constant rows scores
        // through the runner without failures
        let peer = dir.join("peers/constant");
        std::fs::create_dir_all(&peer).unwrap();
        for line in manifest.lines().skip(1) {
            let key = line.split(',').next().unwrap();
            let off = std::fs::read_to_string(dir.join(format!("meshes/{key}.off"))).unwrap();
            let n: usize = off
                .lines()
                .nth(1)
                .unwrap()
                .split(' ')
                .next()
                .unwrap()
                .parse()
                .unwrap();
            let rows = "1,1\n".repeat(n);
            std::fs::write(peer.join(format!("{key}.csv")), format!("k1,k2\n{rows}")).unwrap();
        }
        let methods: Vec<Box<dyn CurvatureEstimator>> = peer_methods(&dir)
            .unwrap()
            .into_iter()
            .map(|p| Box::new(p) as Box<dyn CurvatureEstimator>)
            .collect();
        let results = super::super::run(&config, &methods, |_, _| {}).unwrap();
        assert!(results.failures.is_empty(), "{:?}", results.failures);
        // the icosphere-like regular sphere has radius 1: k = 1 everywhere, so the constant
        // peer's RMS of H is 0 up to the mesh's own truth, which is exact
        let s = results.summary(0, 0, super::super::Metric::RmsH);
        assert!(s.mean.unwrap() < 1e-12, "{:?}", s.mean);
    }
}
