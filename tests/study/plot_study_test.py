"""study/plot_study.py on a small synthetic study: the four figures exist, are PNGs, are not blank."""

import csv
import os
import pathlib
import subprocess
import sys
import tempfile
import unittest

import matplotlib

matplotlib.use("Agg")
import matplotlib.image  # noqa: E402
import numpy as np  # noqa: E402

SOURCE_DIR = pathlib.Path(os.environ.get("PENUMBRA_SOURCE_DIR",
                                         pathlib.Path(__file__).resolve().parents[2]))
PLOT_SCRIPT = SOURCE_DIR / "study" / "plot_study.py"
FIGURES = ("error_vs_time.png", "links_vs_eps.png", "radiosity.png", "error_maps.png")
N = 8
HEADER = ("method,oracle,eps,T,samples,links,rays,seconds_load,seconds_refine,seconds_solve,"
          "seconds_total,seconds_process,rms,rms_penumbra,max_error,grid_file").split(",")


def write_grid(path, rgb):
    with open(path, "w", newline="") as grid_file:
        writer = csv.writer(grid_file)
        writer.writerow(["i", "j", "r", "g", "b"])
        for j in range(N):
            for i in range(N):
                writer.writerow([i, j, *rgb[i, j]])


def write_synthetic_study(directory):
    """A lit patch with a soft shadow edge; runs are the reference plus noise that shrinks with ε."""
    rng = np.random.default_rng(7)
    x = (np.arange(N) + 0.5) / N
    light = np.exp(-((x[:, None] - 0.4) ** 2 + (x[None, :] - 0.6) ** 2) * 4)
    shadow = np.clip((x[:, None] - 0.3) / 0.3, 0, 1) * np.ones((1, N))
    reference = (light * shadow)[..., None] * np.array([0.7, 0.6, 0.5])
    write_grid(directory / "reference_grid.csv", reference)
    in_penumbra = (0 < shadow) & (shadow < 1)
    with open(directory / "penumbra_mask.csv", "w", newline="") as mask_file:
        writer = csv.writer(mask_file)
        writer.writerow(["i", "j", "penumbra"])
        for j in range(N):
            for i in range(N):
                writer.writerow([i, j, int(in_penumbra[i, j])])
    rows = []
    runs = [("penumbra", oracle, eps, t, 16) for oracle, t in (("ceb", 0), ("tebw", 25))
            for eps in (1e-2, 1e-3, 1e-4)]
    runs += [("cycles", "", "", "", samples) for samples in (64, 1024)]
    for index, (method, oracle, eps, t, samples) in enumerate(runs):
        noise_level = eps * 10 if method == "penumbra" else 0.5 / np.sqrt(samples)
        run = reference * (1 + noise_level * rng.standard_normal(reference.shape))
        grid_file = f"grid_{index}.csv"
        write_grid(directory / grid_file, run)
        error = run - reference
        seconds = 0.1 / eps ** 0.5 if method == "penumbra" else samples * 0.01
        links = int(50 / eps ** 0.7) if method == "penumbra" else ""
        rows.append([method, oracle, eps, t, samples, links, "", 0.01, seconds / 2, seconds / 4,
                     seconds, seconds + 0.05, np.sqrt(np.mean(error ** 2)),
                     np.sqrt(np.mean(error[in_penumbra] ** 2)), np.abs(error).max(),
                     grid_file])
    with open(directory / "study.csv", "w", newline="") as study_file:
        writer = csv.writer(study_file)
        writer.writerow(HEADER)
        writer.writerows(rows)


def run_plot(directory):
    return subprocess.run([sys.executable, str(PLOT_SCRIPT), str(directory)], capture_output=True,
                          text=True, timeout=300)


class PlotStudyTest(unittest.TestCase):
    def test_writes_four_readable_non_blank_pngs(self):
        with tempfile.TemporaryDirectory(prefix="plot_study_test_") as temporary:
            directory = pathlib.Path(temporary)
            write_synthetic_study(directory)
            result = run_plot(directory)
            self.assertEqual(result.returncode, 0, result.stderr)
            for name in FIGURES:
                path = directory / name
                self.assertTrue(path.is_file(), f"{name} was not written")
                self.assertEqual(path.read_bytes()[:8], b"\x89PNG\r\n\x1a\n", name)
                pixels = matplotlib.image.imread(path)
                self.assertGreaterEqual(min(pixels.shape[:2]), 300, f"{name}: {pixels.shape}")
                self.assertGreater(pixels[..., :3].var(), 0, f"{name} is blank")

    def test_missing_input_exits_non_zero_naming_the_file(self):
        with tempfile.TemporaryDirectory(prefix="plot_study_test_") as temporary:
            directory = pathlib.Path(temporary)
            write_synthetic_study(directory)
            (directory / "penumbra_mask.csv").unlink()
            result = run_plot(directory)
        self.assertNotEqual(result.returncode, 0)
        self.assertIn("penumbra_mask.csv not found", result.stderr)
        self.assertEqual(len(result.stderr.strip().splitlines()), 1, result.stderr)


if __name__ == "__main__":
    unittest.main()
