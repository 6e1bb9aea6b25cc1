#!/usr/bin/python3
"""The Cornell box rendered by POV-Ray from Penumbra's lightmaps, beside Cycles, and their difference.

    python3 scripts/render_comparison.py --penumbra build/penumbra -o OUTDIR [--size 400] \
        [--cycles-samples 1024] [--image docs/images/cornell-pov-vs-cycles.png]

1. Bakes examples/cornell at the defaults: `penumbra bake ... --lightmaps --pov --camera camera.json`.
2. Renders the bake's scene.pov with POV-Ray to OUTDIR/pov.exr: linear, every pixel supersampled 4×4,
   the background made transparent (alpha = coverage) by a two-line wrapper, the scene untouched.
   Its surfaces emit their lightmaps' radiosity B as the radiance B/π (exporters/pov.cpp, exposure 1),
   so the comparison multiplies POV-Ray's values by π.
3. Renders the OBJ/MTL with Cycles (scripts/cycles_render.py: study/cycles_bake.py's materials and
   settings, whose pixels are B) from the same camera at the same size, box filter, no denoising.
4. Compares the two in linear luminance over pixels both cover fully (not the background), writes the
   picture (three panels: POV-Ray | Cycles | signed difference in % of the local Cycles luminance;
   the first two shown through Blender's "Standard" view, sRGB at exposure 0) and prints the mean and
   RMS relative difference, Cycles' own noise (from its two half-sample renders), the camera check
   (the shift and scale between the two images' outlines) and each step's wall time; the same figures
   go to OUTDIR/comparison.json.

Needs /usr/bin/python3 with numpy, matplotlib and OpenImageIO, `povray` 3.7 and `blender` 3.4.
"""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the non-interactive backend is chosen)
import numpy as np  # noqa: E402
import OpenImageIO as oiio  # noqa: E402

REPOSITORY = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENE = os.path.join(REPOSITORY, "examples", "cornell", "cornell.obj")
CAMERA = os.path.join(REPOSITORY, "examples", "cornell", "camera.json")
CYCLES_SCRIPT = os.path.join(REPOSITORY, "scripts", "cycles_render.py")
DEFAULT_IMAGE = os.path.join(REPOSITORY, "docs", "images", "cornell-pov-vs-cycles.png")
REC709_LUMINANCE = np.array([0.2126, 0.7152, 0.0722])
DIFFERENCE_RANGE_PERCENT = 10  # the colour bar reaches ±10%, a few times Cycles' noise at 1024 samples


def parse_arguments():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--penumbra", required=True, help="the penumbra executable")
    parser.add_argument("-o", "--out-dir", required=True, help="work directory (bake, renders)")
    parser.add_argument("--size", type=int, default=400, help="image width and height in pixels")
    parser.add_argument("--cycles-samples", type=int, default=1024, help="Cycles samples per pixel")
    parser.add_argument("--image", default=DEFAULT_IMAGE, help="the picture to write")
    parser.add_argument("--blender", default="blender", help="the Blender executable")
    parser.add_argument("--povray", default="povray", help="the POV-Ray executable")
    parser.add_argument("--threads", type=int, default=2, help="Cycles' CPU threads")
    arguments = parser.parse_args()
    if arguments.size < 16:
        parser.error("--size must be at least 16")
    if arguments.cycles_samples < 2 or arguments.cycles_samples % 2:
        parser.error("--cycles-samples must be even and at least 2")
    return arguments


def machine():
    """The processor's name and the core count, for the picture's title."""
    with open("/proc/cpuinfo") as cpuinfo:
        names = [line.split(":", 1)[1].strip() for line in cpuinfo if line.startswith("model name")]
    return f"{os.cpu_count()} cores of {names[0] if names else 'an unnamed processor'}"


def run_timed(command, cwd=None):
    """Runs command, failing with its output; returns its wall time in seconds."""
    start = time.perf_counter()
    result = subprocess.run(command, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    seconds = time.perf_counter() - start
    if result.returncode != 0:
        sys.exit(f"render_comparison: {' '.join(command)} failed ({result.returncode}):\n"
                 f"{result.stdout[-3000:]}")
    return seconds


def read_rgba(path):
    pixels = oiio.ImageBuf(path).get_pixels(oiio.FLOAT)
    if pixels is None or pixels.ndim != 3 or pixels.shape[2] != 4:
        sys.exit(f"render_comparison: {path} is not an RGBA image")
    return pixels


def standard_view(rgb):
    """Blender's "Standard" view at exposure 0: linear values clipped to [0, 1], sRGB-encoded."""
    linear = np.clip(rgb, 0.0, 1.0)
    return np.where(linear <= 0.0031308, 12.92 * linear, 1.055 * linear ** (1 / 2.4) - 0.055)


def outline(alpha, luminance):
    """Where the image changes: coverage edges and the edges of log luminance, as one magnitude."""
    field = alpha + np.log(luminance + 1e-3)
    gy, gx = np.gradient(field)
    return np.hypot(gx, gy)


def subpixel_shift(reference, moved, reach=3):
    """The (dx, dy) that best lays moved on reference, by correlation refined by a parabola."""
    a, b = reference - reference.mean(), moved - moved.mean()
    scores = np.zeros((2 * reach + 1, 2 * reach + 1))
    for iy, dy in enumerate(range(-reach, reach + 1)):
        for ix, dx in enumerate(range(-reach, reach + 1)):
            scores[iy, ix] = np.sum(a[reach:-reach, reach:-reach] *
                                    np.roll(b, (-dy, -dx), (0, 1))[reach:-reach, reach:-reach])
    iy, ix = np.unravel_index(np.argmax(scores), scores.shape)

    def vertex(left, centre, right):
        denominator = left - 2 * centre + right
        return 0.0 if denominator == 0 else 0.5 * (left - right) / denominator

    fx = vertex(*scores[iy, ix - 1:ix + 2]) if 0 < ix < 2 * reach else 0.0
    fy = vertex(*scores[iy - 1:iy + 2, ix]) if 0 < iy < 2 * reach else 0.0
    return ix - reach + fx, iy - reach + fy


def camera_check(pov, cycles):
    """Shift (px) and scale between the images: outlines' correlation, coverage's area and centre."""
    dx, dy = subpixel_shift(outline(cycles[..., 3], cycles[..., :3] @ REC709_LUMINANCE),
                            outline(pov[..., 3], pov[..., :3] @ REC709_LUMINANCE))
    rows, columns = np.indices(pov.shape[:2])
    centres = [(np.sum(image[..., 3] * columns) / np.sum(image[..., 3]),
                np.sum(image[..., 3] * rows) / np.sum(image[..., 3])) for image in (pov, cycles)]
    return {"outline_shift_px": (dx, dy),
            "coverage_area_ratio": float(np.sum(pov[..., 3]) / np.sum(cycles[..., 3])),
            "coverage_centre_shift_px": (centres[0][0] - centres[1][0], centres[0][1] - centres[1][1])}


def compare(pov, cycles_a, cycles_b):
    cycles = 0.5 * (cycles_a + cycles_b)
    surface = (pov[..., 3] >= 1.0) & (cycles_a[..., 3] >= 1.0) & (cycles_b[..., 3] >= 1.0)
    pov_luminance = pov[..., :3] @ REC709_LUMINANCE
    cycles_luminance = cycles[..., :3] @ REC709_LUMINANCE
    relative = np.full(pov_luminance.shape, np.nan)
    relative[surface] = pov_luminance[surface] / cycles_luminance[surface] - 1
    halves = [image[..., :3] @ REC709_LUMINANCE for image in (cycles_a, cycles_b)]
    # The N-sample mean is off its limit by about half the halves' difference.
    noise = (halves[0] - halves[1])[surface] / (halves[0] + halves[1])[surface]
    values = relative[surface]
    rms = float(np.sqrt(np.mean(values ** 2)))
    noise_rms = float(np.sqrt(np.mean(noise ** 2)))
    return cycles, relative, {
        "pixels": int(surface.sum()),
        "mean_relative": float(np.mean(values)),
        "rms_relative": rms,
        "cycles_noise_rms": noise_rms,
        "rms_relative_without_noise": math.sqrt(max(rms ** 2 - noise_rms ** 2, 0.0)),
        "fraction_beyond_range": float(np.mean(np.abs(values) > DIFFERENCE_RANGE_PERCENT / 100)),
    }


def draw(pov, cycles, relative, figures, settings, image_path):
    size = pov.shape[0]
    figure, axes = plt.subplots(1, 3, figsize=(3 * size / 100 + 1.2, size / 100 + 1.3), dpi=100,
                                gridspec_kw={"width_ratios": [1, 1, 1.08]})
    axes[0].imshow(standard_view(pov[..., :3]))
    axes[0].set_title(f"POV-Ray from Penumbra's lightmaps\nbake {settings['bake_seconds']:.1f} s, "
                      f"render {settings['pov_seconds']:.1f} s", fontsize=9)
    axes[1].imshow(standard_view(cycles[..., :3]))
    axes[1].set_title(f"Cycles {settings['samples']} spp, no denoising\n"
                      f"render {settings['cycles_seconds']:.0f} s", fontsize=9)
    colour_map = plt.get_cmap("RdBu_r").copy()
    colour_map.set_bad("black")
    shown = axes[2].imshow(100 * relative, cmap=colour_map, vmin=-DIFFERENCE_RANGE_PERCENT,
                           vmax=DIFFERENCE_RANGE_PERCENT)
    axes[2].set_title(f"(POV-Ray − Cycles) / Cycles, luminance\nmean {100 * figures['mean_relative']:+.2f}%, "
                      f"RMS {100 * figures['rms_relative']:.2f}% (Cycles noise {100 * figures['cycles_noise_rms']:.2f}%)",
                      fontsize=9)
    bar = figure.colorbar(shown, ax=axes[2], fraction=0.046, pad=0.03)
    bar.set_label("% of the local Cycles value", fontsize=8)
    bar.ax.tick_params(labelsize=8)
    for axis in axes:
        axis.set_xticks([])
        axis.set_yticks([])
    figure.suptitle(f"Cornell box, {size}×{size}, Standard view, exposure 0: Penumbra defaults "
                    f"({settings['oracle'].upper()}, Feps {settings['eps']:g}) against Cycles; "
                    f"{settings['machine']}", fontsize=10)
    figure.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(image_path)), exist_ok=True)
    figure.savefig(image_path)
    plt.close(figure)


def main():
    arguments = parse_arguments()
    out_dir = os.path.abspath(arguments.out_dir)
    bake_dir = os.path.join(out_dir, "bake")
    os.makedirs(out_dir, exist_ok=True)
    bake_seconds = run_timed([arguments.penumbra, "bake", SCENE, "-o", bake_dir, "--lightmaps", "--pov",
                              "--camera", CAMERA, "--progress", "none"])
    with open(os.path.join(bake_dir, "scene_with_alpha.pov"), "w") as wrapper:
        # The last background wins: transparent, so that alpha marks the background as Cycles' does.
        wrapper.write('#include "scene.pov"\nbackground { rgbt <0, 0, 0, 1> }\n')
    # Every pixel (threshold 0) gets a 4×4 grid of samples: a box filter, like Cycles' below.
    pov_seconds = run_timed([arguments.povray, "+Iscene_with_alpha.pov", "+Opov.exr", "+FE", "+UA",
                             f"+W{arguments.size}", f"+H{arguments.size}", "+A0.0", "+AM1", "+R4",
                             "-J", "-D", "Display=off", "Verbose=off"], cwd=bake_dir)
    shutil.move(os.path.join(bake_dir, "pov.exr"), os.path.join(out_dir, "pov.exr"))
    cycles_dir = os.path.join(out_dir, "cycles")
    cycles_process_seconds = run_timed([arguments.blender, "-b", "--factory-startup", "-noaudio",
                                        "--python", CYCLES_SCRIPT, "--", "--scene", SCENE,
                                        "--camera", CAMERA, "--size", str(arguments.size),
                                        "--samples", str(arguments.cycles_samples),
                                        "--out-dir", cycles_dir, "--threads", str(arguments.threads)])
    with open(os.path.join(cycles_dir, "cycles.json")) as info:
        cycles_seconds = json.load(info)["render_seconds"]

    pov = read_rgba(os.path.join(out_dir, "pov.exr"))
    pov[..., :3] *= math.pi  # POV-Ray shows B/π (exposure 1); Cycles shows B
    cycles_a = read_rgba(os.path.join(cycles_dir, "cycles_a.exr"))
    cycles_b = read_rgba(os.path.join(cycles_dir, "cycles_b.exr"))
    cycles, relative, figures = compare(pov, cycles_a, cycles_b)
    camera = camera_check(pov, cycles)
    with open(os.path.join(bake_dir, "stats.json")) as stats_file:
        stats = json.load(stats_file)
    settings = {"bake_seconds": bake_seconds, "pov_seconds": pov_seconds,
                "cycles_seconds": cycles_seconds, "samples": arguments.cycles_samples,
                "oracle": stats["oracle"], "eps": stats["eps"], "machine": machine()}
    draw(pov, cycles, relative, figures, settings, arguments.image)
    with open(os.path.join(out_dir, "comparison.json"), "w") as summary:
        json.dump({**figures, **camera, **settings, "cycles_process_seconds": cycles_process_seconds},
                  summary, indent=2)
        summary.write("\n")

    print(f"picture: {arguments.image}")
    print(f"wall time: penumbra bake {bake_seconds:.1f} s, povray {pov_seconds:.1f} s, "
          f"cycles {arguments.cycles_samples} spp {cycles_seconds:.1f} s "
          f"(Blender process {cycles_process_seconds:.1f} s)")
    print(f"over {figures['pixels']} surface pixels, (POV-Ray - Cycles) / Cycles in luminance: "
          f"mean {100 * figures['mean_relative']:+.2f}%, RMS {100 * figures['rms_relative']:.2f}% "
          f"(Cycles' own noise {100 * figures['cycles_noise_rms']:.2f}% RMS; without it "
          f"{100 * figures['rms_relative_without_noise']:.2f}%); beyond ±{DIFFERENCE_RANGE_PERCENT}%: "
          f"{100 * figures['fraction_beyond_range']:.2f}% of pixels")
    shift, centre = camera["outline_shift_px"], camera["coverage_centre_shift_px"]
    print(f"camera: outlines shifted by ({shift[0]:+.3f}, {shift[1]:+.3f}) px, coverage centre by "
          f"({centre[0]:+.3f}, {centre[1]:+.3f}) px, coverage area ratio {camera['coverage_area_ratio']:.5f}")


if __name__ == "__main__":
    main()
