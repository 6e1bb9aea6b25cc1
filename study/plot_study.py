"""Plots of a `penumbra study` run: error against time, links against tolerance, radiosity images.

    /usr/bin/python3 study/plot_study.py DIR

Reads DIR/study.csv (one row per run: method, oracle, eps, T, samples, links, rays, seconds_*, rms,
rms_penumbra, max_error, grid_file), DIR/reference_grid.csv (i,j,r,g,b) and DIR/penumbra_mask.csv
(i,j,penumbra), and each run's grid_file (i,j,r,g,b, relative to DIR). Writes DIR/error_vs_time.png,
DIR/links_vs_eps.png, DIR/radiosity.png and DIR/error_maps.png. A missing or malformed input prints
one line and exits with status 1.
"""

import argparse
import csv
import math
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
from matplotlib.collections import LineCollection  # noqa: E402
import numpy as np  # noqa: E402

STUDY_COLUMNS = ("method", "oracle", "eps", "T", "samples", "links", "rays", "seconds_load",
                 "seconds_refine", "seconds_solve", "seconds_total", "seconds_process", "rms",
                 "rms_penumbra", "max_error", "grid_file")
NUMERIC_COLUMNS = STUDY_COLUMNS[2:15]
WEIGHTED_ORACLES = ("cebw", "tebw")
LUMINANCE_WEIGHTS = np.array([0.2126, 0.7152, 0.0722])  # Rec. 709, for linear RGB
CYCLES_STYLE = {"color": "black", "marker": "s", "linestyle": "--"}


class StudyError(Exception):
    pass


def read_rows(path, required):
    if not path.is_file():
        raise StudyError(f"{path} not found")
    with open(path, newline="") as table:
        reader = csv.DictReader(table)
        missing = [column for column in required if column not in (reader.fieldnames or [])]
        if missing:
            raise StudyError(f"{path}: missing column(s) {', '.join(missing)}")
        return list(reader)


def number(text):
    """The value of a numeric cell; an empty cell (a column that does not apply) is NaN."""
    return float(text) if text.strip() else math.nan


def read_grid(path, columns, n=None):
    """Returns values[i, j, column] of an i,j,... grid file, checking every cell is present."""
    rows = read_rows(path, ("i", "j") + columns)
    size = n or int(math.isqrt(len(rows)))
    if len(rows) != size * size:
        raise StudyError(f"{path}: {len(rows)} rows, expected {size}x{size} cells")
    values = np.full((size, size, len(columns)), np.nan)
    try:
        for row in rows:
            values[int(row["i"]), int(row["j"])] = [float(row[c]) for c in columns]
    except (ValueError, IndexError) as error:
        raise StudyError(f"{path}: bad row ({error})")
    if np.isnan(values).any():
        raise StudyError(f"{path}: some cells are missing")
    return values


def read_study(directory):
    runs = []
    for line, row in enumerate(read_rows(directory / "study.csv", STUDY_COLUMNS), 2):
        try:
            run = {column: number(row[column]) for column in NUMERIC_COLUMNS}
        except ValueError as error:
            raise StudyError(f"{directory / 'study.csv'}:{line}: {error}")
        run.update(method=row["method"].strip(), oracle=row["oracle"].strip(),
                   grid_file=row["grid_file"].strip())
        if run["method"] not in ("penumbra", "cycles"):
            raise StudyError(f"{directory / 'study.csv'}:{line}: unknown method '{run['method']}'")
        run["series"] = series_name(run)
        run["label"] = run_label(run)
        runs.append(run)
    if not runs:
        raise StudyError(f"{directory / 'study.csv'}: no runs")
    return runs


def series_name(run):
    """Runs joined by one curve: Cycles, or one oracle (and its T when the oracle is weighted)."""
    if run["method"] == "cycles":
        return "Cycles"
    if run["oracle"] in WEIGHTED_ORACLES:
        return f"{run['oracle'].upper()}, T={run['T']:g}"
    return run["oracle"].upper()


def run_label(run):
    if run["method"] == "cycles":
        return f"Cycles, {run['samples']:g} samples"
    return f"{run['series']}, ε={run['eps']:g}"


def luminance(rgb):
    return rgb @ LUMINANCE_WEIGHTS


def series_of(runs):
    """{series name: runs}, Penumbra's series first, each sorted from coarse to fine."""
    grouped = {}
    for run in runs:
        grouped.setdefault(run["series"], []).append(run)
    for name, members in grouped.items():
        if name == "Cycles":
            members.sort(key=lambda run: run["samples"])
        else:
            members.sort(key=lambda run: -run["eps"])
    return dict(sorted(grouped.items(), key=lambda item: (item[0] == "Cycles", item[0])))


def plot_error_vs_time(runs, path):
    figure, panels = plt.subplots(1, 2, figsize=(13, 5.5))
    for panel, error_key, title in (
            (panels[0], "rms", "RMS error over the whole grid"),
            (panels[1], "rms_penumbra", "RMS error in the penumbra cells")):
        for index, (name, members) in enumerate(series_of(runs).items()):
            shown = [run for run in members if run["seconds_process"] > 0 and run[error_key] > 0]
            if not shown:
                continue
            style = CYCLES_STYLE if name == "Cycles" else {"color": f"C{index}", "marker": "o"}
            panel.plot([run["seconds_process"] for run in shown],
                       [run[error_key] for run in shown], label=name, **style)
            for run in shown:
                tag = f"{run['samples']:g}" if name == "Cycles" else f"{run['eps']:g}"
                panel.annotate(tag, (run["seconds_process"], run[error_key]), fontsize=7,
                               xytext=(4, 3), textcoords="offset points", color=style["color"])
        panel.set_xscale("log")
        panel.set_yscale("log")
        panel.set_xlabel("wall time of the whole process (s)")
        panel.set_ylabel("RMS error of the radiosity against the reference")
        panel.set_title(title)
        panel.grid(True, which="both", alpha=0.3)
        panel.legend(fontsize=8)
    figure.suptitle("Error against time: Penumbra's oracles (points labelled by ε) "
                    "and Cycles (points labelled by samples per texel)")
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def plot_links_vs_eps(runs, path):
    figure, axes = plt.subplots(figsize=(7, 5.5))
    for index, (name, members) in enumerate(series_of(runs).items()):
        shown = [run for run in members if name != "Cycles" and run["eps"] > 0 and run["links"] > 0]
        if shown:
            axes.plot([run["eps"] for run in shown], [run["links"] for run in shown],
                      marker="o", color=f"C{index}", label=name)
    axes.set_xscale("log")
    axes.set_yscale("log")
    axes.set_xlabel("form-factor tolerance ε")
    axes.set_ylabel("links after refinement")
    axes.set_title("Links against tolerance, per refinement oracle")
    axes.grid(True, which="both", alpha=0.3)
    if axes.get_legend_handles_labels()[0]:
        axes.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def image_grid(count):
    """A figure with one small square axes per image, plus room on the right for a colour bar."""
    columns = min(count, max(3, math.ceil(math.sqrt(count))))
    rows = math.ceil(count / columns)
    figure, axes = plt.subplots(rows, columns, figsize=(2.3 * columns + 1.2, 2.5 * rows + 0.8),
                                squeeze=False)
    for unused in axes.flat[count:]:
        unused.set_axis_off()
    return figure, axes.flat[:count]


def mask_outline(mask):
    """Segments along the cell edges that separate penumbra cells from the others."""
    segments = []
    for i, j in zip(*np.nonzero(mask[1:, :] != mask[:-1, :])):
        segments.append([(i + 0.5, j - 0.5), (i + 0.5, j + 0.5)])
    for i, j in zip(*np.nonzero(mask[:, 1:] != mask[:, :-1])):
        segments.append([(i - 0.5, j + 0.5), (i + 0.5, j + 0.5)])
    return segments


def show_images(images, titles, mask, colour_map, scale_label, suptitle, path):
    """Draws each n×n image (cell i across, j up) with one shared scale and the penumbra outlined."""
    vmax = max(float(np.max(image)) for image in images) or 1.0
    figure, axes = image_grid(len(images))
    for panel, image, title in zip(axes, images, titles):
        drawn = panel.imshow(image.T, origin="lower", cmap=colour_map, vmin=0.0, vmax=vmax,
                             interpolation="nearest")
        panel.add_collection(LineCollection(mask_outline(mask), colors="white", linewidths=0.8))
        panel.set_title(title, fontsize=8)
        panel.set_xticks([])
        panel.set_yticks([])
    figure.suptitle(suptitle + "  (grid cell i across, j up; white outline: penumbra cells)",
                    fontsize=10)
    figure.tight_layout(rect=(0, 0, 0.87, 1))
    bar_axes = figure.add_axes((0.89, 0.15, 0.02, 0.7))
    figure.colorbar(drawn, cax=bar_axes, label=scale_label)
    figure.savefig(path, dpi=110)
    plt.close(figure)


def main(argv):
    arguments = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    arguments.add_argument("directory", type=pathlib.Path, help="the study's output directory")
    directory = arguments.parse_args(argv).directory
    runs = read_study(directory)
    reference = luminance(read_grid(directory / "reference_grid.csv", ("r", "g", "b")))
    n = reference.shape[0]
    mask = read_grid(directory / "penumbra_mask.csv", ("penumbra",), n)[..., 0]
    for run in runs:
        run["luminance"] = luminance(read_grid(directory / run["grid_file"], ("r", "g", "b"), n))
    ordered = [run for members in series_of(runs).values() for run in members]

    plot_error_vs_time(runs, directory / "error_vs_time.png")
    plot_links_vs_eps(runs, directory / "links_vs_eps.png")
    show_images([reference] + [run["luminance"] for run in ordered],
                ["reference"] + [run["label"] for run in ordered], mask, "inferno",
                "luminance of the radiosity", "Radiosity over the receiver",
                directory / "radiosity.png")
    reference_max = float(reference.max()) or 1.0
    show_images([np.abs(run["luminance"] - reference) / reference_max for run in ordered],
                [run["label"] for run in ordered], mask, "viridis",
                "|run − reference| / max(reference)", "Error against the reference",
                directory / "error_maps.png")


if __name__ == "__main__":
    try:
        main(sys.argv[1:])
    except StudyError as error:
        print(f"plot_study: {error}", file=sys.stderr)
        sys.exit(1)
