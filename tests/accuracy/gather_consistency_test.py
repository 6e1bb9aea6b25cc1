"""The final gather against the rendering equation it solves: at points of the empty Cornell box's
ceiling (tests/data/scenes/cornell_empty.obj; lit by reflected light alone), Penumbra's value must
equal the ceiling's reflectance times the mean of Penumbra's own values where 100,000 cosine-
distributed rays from the point first meet a surface (cast by the independent path tracer's ray
caster, tests/reference/path_tracer.py). Before 22 Dec two errors broke it: a triangle leaf was
gathered at the midpoint of an edge instead of its centre (the ceiling by the red wall, whose
leaves are triangles, 3.3% too dark in red), and near sources were taken at their mean radiosity
(the ceiling 19 mm from the back wall 12% too bright: the top of that wall, dim where the lamp
grazes it, is most of what such a point sees; FinalGather::source_light now takes them part by part)."""
import os
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "reference"))
import path_tracer  # noqa: E402
from face_means import within  # noqa: E402

SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]
CLI = os.environ["PENUMBRA_CLI"]
SCENE = os.path.join(SOURCE, "tests/data/scenes/cornell_empty.obj")
CEILING_NORMAL = np.array([0.0, -1.0, 0.0])
POINTS = np.array([
    [530, 548.8, 100],   # 26 mm from the red wall (triangles)
    [300, 548.8, 540],   # 19 mm from the back wall
    [300, 548.8, 450],
    [150, 548.8, 300],
    [400, 548.8, 150],
])
RAYS = 100_000
BOUND = 0.02  # per channel; the estimate's standard error is 0.2-0.5%, the worst point 1.4% (22 Dec)


def main():
    scene = path_tracer.load_obj(SCENE)
    tracer = path_tracer.PathTracer(scene)
    rng = np.random.default_rng(11)
    hits, rows_of = [], []
    for point in POINTS:
        origins = np.tile(point + 1e-6 * scene.diagonal * CEILING_NORMAL, (RAYS, 1))
        directions = path_tracer.cosine_directions(np.tile(CEILING_NORMAL, (RAYS, 1)), rng)
        distance, triangle, front = tracer.closest_hit(origins, directions)
        landed = (triangle >= 0) & front  # the rest leave through the open front or meet a back face: 0
        at = origins[landed] + distance[landed, None] * directions[landed]
        normals = tracer.normal[triangle[landed]]
        hits.append(np.hstack([at + 1e-7 * scene.diagonal * normals, normals]))
        rows_of.append(landed)
    probes = np.vstack([np.hstack([POINTS, np.tile(CEILING_NORMAL, (len(POINTS), 1))])] + hits)
    with tempfile.TemporaryDirectory() as work:
        np.savetxt(os.path.join(work, "probes.csv"), probes, delimiter=",", fmt="%.9g", header="x,y,z,nx,ny,nz",
                   comments="")
        subprocess.run([CLI, "bake", SCENE, "-o", os.path.join(work, "out"), "--probe", os.path.join(work, "probes.csv"),
                        "--progress", "none"], check=True)
        values = np.loadtxt(os.path.join(work, "out", "probe.csv"), delimiter=",", skiprows=1)[:, 3:6]
    reflectance = scene.face_kd[tracer.locate(POINTS.astype(float), np.tile(CEILING_NORMAL, (len(POINTS), 1)))]
    failed = False
    start = len(POINTS)
    for k, point in enumerate(POINTS):
        seen = np.zeros((RAYS, 3))
        seen[rows_of[k]] = values[start:start + rows_of[k].sum()]
        start += rows_of[k].sum()
        one_bounce = reflectance[k] * seen.mean(axis=0)
        failed |= not within(f"ceiling at {point.tolist()} against rho x what it sees", values[k], one_bounce, BOUND)
    print("failed" if failed else "passed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
