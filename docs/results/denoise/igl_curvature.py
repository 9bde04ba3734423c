"""libigl's quadric fit (igl.principal_curvature, radius 2) of an OFF mesh, written as a CSV whose
first two columns are k1, k2 (the columns docs/results/fandisk/planar.py reads).
Usage: igl_curvature.py mesh.off out.csv  (needs `pip install libigl numpy`)."""
import sys

import igl
import numpy as np

v, f = igl.read_triangle_mesh(sys.argv[1])
_, _, k1, k2 = igl.principal_curvature(v, f, radius=2)[:4]
np.savetxt(sys.argv[2], np.stack([k1, k2], axis=1), delimiter=",", header="k1,k2", comments="")
