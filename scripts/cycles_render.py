"""Renders an OBJ/MTL scene with Cycles from a Penumbra camera.json, as linear OpenEXR images.

Run with Blender's bundled Python (scripts/render_comparison.py does):
    blender -b --factory-startup -noaudio --python scripts/cycles_render.py -- \
        --scene S.obj --camera camera.json --size 400 --samples N --out-dir DIR [--threads 2]

The scene, its materials and Cycles' settings are study/cycles_bake.py's, imported from there so that
the two cannot drift apart: Diffuse BSDF of colour Kd, emitters add Emission(Ke, strength 1) from the
front face only, world black, 32 bounces, no clamping, adaptive sampling and denoising off. With these
a pixel's value is the radiosity B of the surface it shows, in Penumbra's units.

The N samples are split into two renders of N/2 with different seeds, written as DIR/cycles_a.exr and
DIR/cycles_b.exr (RGBA, linear, alpha = coverage): their mean is the N-sample image and their
difference measures its noise. DIR/cycles.json holds {"samples", "render_seconds" (both renders),
"process_seconds" (Blender's start-up included), "blender"}.
"""

import argparse
import json
import math
import os
import sys
import time

import bpy
import mathutils

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "study"))
import cycles_bake  # noqa: E402  (found through the path above)


def parse_arguments(argv):
    parser = argparse.ArgumentParser(prog="cycles_render.py", description=__doc__.split("\n")[0])
    parser.add_argument("--scene", required=True, help="OBJ file (with its MTL libraries)")
    parser.add_argument("--camera", required=True, help="Penumbra camera JSON")
    parser.add_argument("--size", type=int, default=400, help="image width and height in pixels")
    parser.add_argument("--samples", type=int, required=True, help="samples per pixel, even")
    parser.add_argument("--out-dir", required=True, help="directory for the EXRs and cycles.json")
    parser.add_argument("--threads", type=int, default=2, help="CPU threads for Cycles")
    arguments = parser.parse_args(argv)
    if arguments.samples < 2 or arguments.samples % 2:
        parser.error("--samples must be even and at least 2: it is split into two seeds")
    return arguments


def add_camera(scene, camera_path, size):
    """A camera at camera.json's position looking along look_direction with up, in OBJ coordinates."""
    with open(camera_path) as camera_file:
        camera = json.load(camera_file)
    forward = mathutils.Vector(camera["look_direction"]).normalized()
    right = forward.cross(mathutils.Vector(camera["up"])).normalized()
    up = right.cross(forward)
    # Blender's camera looks along its local -z with local +y up.
    rotation = mathutils.Matrix((right, up, -forward)).transposed()
    data = bpy.data.cameras.new("camera")
    data.sensor_fit = "VERTICAL"
    data.angle_y = math.radians(camera["vertical_fov_degrees"])
    data.clip_start, data.clip_end = 1e-3, 1e7  # the scene's units are free; Blender reads them as metres
    blender_camera = bpy.data.objects.new("camera", data)
    blender_camera.matrix_world = mathutils.Matrix.Translation(camera["position"]) @ rotation.to_4x4()
    scene.collection.objects.link(blender_camera)
    scene.camera = blender_camera
    scene.render.resolution_x = scene.render.resolution_y = size
    scene.render.resolution_percentage = 100


def configure_output(scene):
    scene.view_settings.view_transform = "Standard"  # not Filmic: the same display as POV-Ray's
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.render.film_transparent = True  # the world is black either way; alpha marks the background
    scene.cycles.pixel_filter_type = "BOX"  # a pixel averages what it covers, as POV-Ray's supersampling
    scene.cycles.filter_width = 1.0
    settings = scene.render.image_settings
    settings.file_format = "OPEN_EXR"
    settings.color_mode = "RGBA"
    settings.color_depth = "32"
    settings.exr_codec = "ZIP"


def main(argv):
    startup_seconds = cycles_bake.seconds_since_process_start()
    main_start = time.perf_counter()
    arguments = parse_arguments(argv)
    os.makedirs(arguments.out_dir, exist_ok=True)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    positions, objects, material_colours = cycles_bake.read_obj(arguments.scene)
    cycles_bake.build_scene(positions, objects, material_colours)
    scene = bpy.context.scene
    cycles_bake.configure_cycles(scene, arguments.samples // 2, arguments.threads)
    add_camera(scene, arguments.camera, arguments.size)
    configure_output(scene)
    render_seconds = 0.0
    for seed, half in enumerate(("a", "b")):
        scene.cycles.seed = seed
        scene.render.filepath = os.path.join(os.path.abspath(arguments.out_dir), f"cycles_{half}.exr")
        start = time.perf_counter()
        bpy.ops.render.render(write_still=True)
        render_seconds += time.perf_counter() - start
    with open(os.path.join(arguments.out_dir, "cycles.json"), "w") as info:
        json.dump({"samples": arguments.samples, "render_seconds": render_seconds,
                   "process_seconds": startup_seconds + time.perf_counter() - main_start,
                   "blender": bpy.app.version_string}, info, indent=2)
        info.write("\n")


if __name__ == "__main__":
    arguments_after_separator = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    try:
        main(arguments_after_separator)
    except (cycles_bake.BakeError, OSError, KeyError, ValueError) as error:
        print(f"cycles_render: {error}", file=sys.stderr)
        sys.exit(1)
    except Exception as error:  # Blender exits 0 after an uncaught exception in a script
        print(f"cycles_render: unexpected {type(error).__name__}: {error}", file=sys.stderr)
        sys.exit(1)
