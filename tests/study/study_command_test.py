"""`penumbra study` end to end on M3: its exact reference against brute-force integration, its
error figures recomputed from the grids it wrote, and the report and plots present. On M2, the
transport and reconstruction it is given reach every bake: the seed's midpoint is TEB's known bias
above the exact form factor, the independent draw is not."""
import csv
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

CLI = os.environ["PENUMBRA_CLI"]
SOURCE = os.environ["PENUMBRA_SOURCE_DIR"]
M3 = os.path.join(SOURCE, "examples", "m3", "m3.obj")
M2 = os.path.join(SOURCE, "examples", "m2", "m2.obj")
F_M2 = 0.200043776075  # exact, shared/reference-data.md; the floor's Kd is 0.5
GRID = 16


def read_grid(path):
    values = np.zeros((GRID, GRID, 3))
    with open(path) as f:
        for row in csv.DictReader(f):
            values[int(row["j"]), int(row["i"])] = [float(row["r"]), float(row["g"]), float(row["b"])]
    return values


def brute_force_radiosity(x, z, n=160):
    """Floor (Kd 0.5) radiosity at (x, 0, z) under M3's light ([-0.5,0.5]^2 at y=2, facing down, Ke 1)
    past its occluder ([-0.25,0.75] x [-0.5,0.5] at y=1): the kernel summed over a fine grid of the
    light, each light point tested against the occluder square; also the visible fraction."""
    s = (np.arange(n) + 0.5) / n - 0.5
    ly, lx, lz = 2.0, *np.meshgrid(s, s, indexing="ij")
    d = np.stack([lx - x, np.full_like(lx, ly), lz - z], -1)
    r2 = (d ** 2).sum(-1)
    kernel = (d[..., 1] ** 2) / (np.pi * r2 ** 2)  # cos at the floor times cos at the light, both d_y / r
    t = 1.0 / ly
    px, pz = x + t * (lx - x), z + t * (lz - z)
    blocked = (px > -0.25) & (px < 0.75) & (pz > -0.5) & (pz < 0.5)
    area = 1.0 / (n * n)
    return 0.5 * (kernel * ~blocked).sum() * area, 1 - blocked.mean()


class Study(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.out = os.path.join(cls.tmp.name, "study")
        cls.result = subprocess.run(
            [CLI, "study", M3, "-o", cls.out, "--oracles", "ceb,tebw", "--eps", "0.02,0.005", "--T", "45",
             "--grid", str(GRID), "--cycles", "8", "--progress", "plain"],
            capture_output=True, text=True, timeout=900)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def rows(self):
        with open(os.path.join(self.out, "study.csv")) as f:
            return list(csv.DictReader(f))

    def test_runs_and_writes_everything(self):
        self.assertEqual(self.result.returncode, 0, self.result.stderr)
        rows = self.rows()
        self.assertEqual([(r["method"], r["oracle"], float(r["eps"])) for r in rows],
                         [("penumbra", "ceb", 0.02), ("penumbra", "ceb", 0.005), ("penumbra", "tebw", 0.02),
                          ("penumbra", "tebw", 0.005), ("cycles", "", 0.0)])
        for name in ["report.md", "error_vs_time.png", "links_vs_eps.png", "radiosity.png", "error_maps.png"]:
            self.assertGreater(os.path.getsize(os.path.join(self.out, name)), 1000, name)
        with open(os.path.join(self.out, "report.md")) as f:
            report = f.read()
        self.assertIn("exact", report)
        self.assertIn("At equal error", report)

    def test_exact_reference_matches_brute_force(self):
        reference = read_grid(os.path.join(self.out, "reference_grid.csv"))
        with open(os.path.join(self.out, "grid.json")) as f:
            import json
            grid = json.load(f)
        origin, u, v = (np.array(grid[k]) for k in ("origin", "u_axis", "v_axis"))
        for i, j in [(0, 0), (8, 8), (5, 9), (12, 3), (15, 15)]:
            p = origin + (i + 0.5) / GRID * u + (j + 0.5) / GRID * v
            expected, _ = brute_force_radiosity(p[0], p[2])
            self.assertAlmostEqual(reference[j, i, 0], expected, delta=2e-3 * max(expected, 1e-3) + 2e-5, msg=(i, j))

    def test_penumbra_mask_matches_geometry(self):
        with open(os.path.join(self.out, "grid.json")) as f:
            import json
            grid = json.load(f)
        origin, u, v = (np.array(grid[k]) for k in ("origin", "u_axis", "v_axis"))
        mask = np.zeros((GRID, GRID), dtype=bool)
        with open(os.path.join(self.out, "penumbra_mask.csv")) as f:
            for row in csv.DictReader(f):
                mask[int(row["j"]), int(row["i"])] = row["penumbra"] == "1"
        disagreements = 0
        for j in range(GRID):
            for i in range(GRID):
                p = origin + (i + 0.5) / GRID * u + (j + 0.5) / GRID * v
                _, visible = brute_force_radiosity(p[0], p[2], n=120)
                disagreements += mask[j, i] != (0 < visible < 1)
        self.assertGreater(mask.sum(), 0)
        self.assertLessEqual(disagreements, 3)  # cells on a penumbra's very edge

    def test_error_figures_recomputed_from_the_grids(self):
        reference = read_grid(os.path.join(self.out, "reference_grid.csv"))
        peak = reference.max()
        for row in self.rows():
            run = read_grid(os.path.join(self.out, row["grid_file"]))
            cell_error = np.abs(run - reference).max(-1)
            self.assertAlmostEqual(float(row["rms"]), np.sqrt((cell_error ** 2).mean()) / peak, delta=1e-9)
            self.assertAlmostEqual(float(row["max_error"]), cell_error.max() / peak, delta=1e-9)
            self.assertGreater(float(row["seconds_process"]), 0)
        ceb = {float(r["eps"]): float(r["rms"]) for r in self.rows() if r["oracle"] == "ceb"}
        self.assertLess(ceb[0.005], ceb[0.02])


class SharedBakeSettings(unittest.TestCase):
    def study_mean(self, transport):
        """The M2 floor's grid mean from a TEB study with the given transport and the smooth
        reconstruction (the gather would take the emitter's light exactly at each point), and the
        exact reference's mean, both as form factors; and the report."""
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "study")
            subprocess.run([CLI, "study", M2, "-o", out, "--oracles", "teb", "--eps", "0.01", "--grid", str(GRID),
                            "--transport", transport, "--reconstruction", "smooth", "--progress", "none"],
                           check=True, timeout=300)
            run = read_grid(os.path.join(out, "grids", "teb_T45_eps0.01.csv")).mean() / 0.5
            reference = read_grid(os.path.join(out, "reference_grid.csv")).mean() / 0.5
            with open(os.path.join(out, "report.md")) as f:
                return run, reference, f.read()

    def test_transport_reaches_every_bake(self):
        midpoint, reference, report = self.study_mean("midpoint")
        self.assertIn("--transport midpoint --reconstruction smooth", report)
        self.assertAlmostEqual(reference / F_M2, 1, delta=2e-3)
        self.assertGreater(midpoint / F_M2 - 1, 0.05)  # TEB's midpoint on touching squares (Table II)
        independent, _, report = self.study_mean("independent")
        self.assertIn("--transport independent", report)
        self.assertAlmostEqual(independent / F_M2, 1, delta=0.01)


if __name__ == "__main__":
    sys.exit(unittest.main())
