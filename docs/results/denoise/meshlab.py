"""curvest smooth against MeshLab's Taubin, HC Laplacian and two-step smoothing (pymeshlab,
defaults) on the generated CAD shapes at 5% and 10% noise (docs/denoising.md).

Usage: python meshlab.py DIR, where DIR holds the meshes of
`cargo run --release --example denoise_measure -- export DIR` (clean, noisy and curvest-smoothed
PLY per shape, level and seed, and the per-vertex truth CSV: ring index, clean normal).

Metrics against the clean mesh (same vertices, same triangles), averaged over the seeds:
* plane: RMS over the vertices inside a planar face (ring >= 1) of the distance to their clean
  plane, (x - x_clean) . n_clean, in units of the clean median edge L;
* normal: mean angle (degrees) between each face's normal and the clean one, over all faces;
* crease: the same over the faces with a corner on a crease (ring 0).
"""
import sys, glob, os, collections
import numpy as np
import pymeshlab

FILTERS = {
    "taubin": lambda ms: ms.apply_coord_taubin_smoothing(),
    "hc-laplacian": lambda ms: ms.apply_coord_hc_laplacian_smoothing(),
    "two-step": lambda ms: ms.apply_coord_two_steps_smoothing(),
}


def load(path):
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(path)
    return ms


def arrays(ms):
    m = ms.current_mesh()
    return np.array(m.vertex_matrix(), dtype=float), np.array(m.face_matrix(), dtype=int)


def face_normals(v, f):
    c = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    return c / np.linalg.norm(c, axis=1, keepdims=True)


def metrics(clean_v, f, truth, v, L):
    ring, n = truth[:, 0], truth[:, 1:4]
    inside = ring > 0
    d = np.einsum("ij,ij->i", v[inside] - clean_v[inside], n[inside]) / L
    n0, n1 = face_normals(clean_v, f), face_normals(v, f)
    ang = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", n0, n1), -1, 1)))
    crease = (ring[f] == 0).any(axis=1)
    return np.sqrt(np.mean(d * d)), ang.mean(), ang[crease].mean()


def main(folder):
    shapes = sorted({os.path.basename(p)[: -len("_clean.ply")] for p in glob.glob(f"{folder}/*_clean.ply")})
    print("| shape | noise | mesh | plane distance RMS (L) | face-normal error (deg) | crease faces (deg) |")
    print("|---|---|---|---|---|---|")
    for shape in shapes:
        clean_v, f = arrays(load(f"{folder}/{shape}_clean.ply"))
        truth = np.loadtxt(f"{folder}/{shape}_truth.csv", delimiter=",", skiprows=1)
        e = np.linalg.norm(clean_v[f] - clean_v[np.roll(f, 1, axis=1)], axis=2)
        L = np.median(e)
        for level in ("05", "10"):
            acc = collections.defaultdict(list)
            for noisy in sorted(glob.glob(f"{folder}/{shape}_{level}_*_noisy.ply")):
                tag = noisy[: -len("_noisy.ply")]
                v, f2 = arrays(load(noisy))
                assert (f2 == f).all() and len(v) == len(clean_v), noisy
                acc["noisy"].append(metrics(clean_v, f, truth, v, L))
                v, _ = arrays(load(f"{tag}_curvest.ply"))
                acc["curvest smooth"].append(metrics(clean_v, f, truth, v, L))
                for name, run in FILTERS.items():
                    ms = load(noisy)
                    run(ms)
                    v, f3 = arrays(ms)
                    assert (f3 == f).all(), name
                    acc[name].append(metrics(clean_v, f, truth, v, L))
            means = {k: np.mean(np.array(x), axis=0) for k, x in acc.items()}
            for k, m in means.items():
                print(f"| {shape} | {int(level)}% | {k} | {m[0]:.4f} | {m[1]:.3f} | {m[2]:.3f} |")
            best = np.min(np.array([means[k] for k in FILTERS]), axis=0)
            r = means["curvest smooth"] / best
            print(f"| {shape} | {int(level)}% | curvest / best MeshLab | {r[0]:.3f} | {r[1]:.3f} | {r[2]:.3f} |")


if __name__ == "__main__":
    main(sys.argv[1])
