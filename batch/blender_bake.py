"""Bakes one .blend scene of a batch (run by `penumbra batch`, see batch/runner.cpp):

    blender -b --factory-startup -noaudio SCENE.blend --python blender_bake.py -- \
        --addon ADDON_FOLDER --penumbra PENUMBRA --output OUTDIR --baked NAME.baked.blend --settings JSON

Enables the add-on from its folder, gives the scene's Penumbra settings the manifest's, bakes with
penumbra's results in OUTDIR and the lightmaps packed, and saves the baked scene as NAME.baked.blend;
the original is never written. On failure the last line on stderr is penumbra's error event,
{"event": "error", "message": ..., "exit_code": N}, and Blender exits with N."""

import argparse
import json
import os
import shutil
import sys
import tempfile

import addon_utils
import bpy

ADDON = "penumbra"  # the package name the add-on's zip gives it
SCALAR_SETTINGS = ("oracle", "eps", "T", "weighted_links", "samples", "threads")  # batch/manifest.cpp, blend_setting_keys()


def arguments():
    parser = argparse.ArgumentParser(prog="blender_bake.py")
    parser.add_argument("--addon", required=True, help="the add-on's folder (blender_addon/)")
    parser.add_argument("--penumbra", required=True, help="the penumbra executable")
    parser.add_argument("--output", required=True, help="penumbra's output folder")
    parser.add_argument("--baked", required=True, help="where the baked .blend is saved")
    parser.add_argument("--settings", required=True, help="the scene's settings as JSON")
    return parser.parse_args(sys.argv[sys.argv.index("--") + 1:])


def enable_addon(folder, links):
    """Imports the folder as the package 'penumbra' through a link in LINKS, then enables it."""
    os.symlink(os.path.abspath(folder), os.path.join(links, ADDON))
    sys.path.insert(0, links)
    addon_utils.enable(ADDON, default_set=True, handle_error=lambda error: (_ for _ in ()).throw(error))


def apply_settings(scene_settings, settings):
    for key in SCALAR_SETTINGS:
        if key in settings:
            setattr(scene_settings, key, type(getattr(scene_settings, key))(settings[key]))
    vertex_colors, lightmaps = settings.get("vertex_colors", False), settings.get("lightmaps", False)
    scene_settings.target = "BOTH" if vertex_colors and lightmaps else "LIGHTMAPS" if lightmaps else "VERTEX_COLORS"
    if "lightmap_res" in settings:
        scene_settings.size_mode, scene_settings.resolution = "RESOLUTION", int(settings["lightmap_res"])
    scene_settings.scope = "VISIBLE"
    scene_settings.image_storage = "PACK"  # the baked .blend holds its lightmaps: nothing else beside it


def bake(args):
    from penumbra.blender.bake_session import BakeSession  # the add-on, once enabled

    bpy.context.preferences.addons[ADDON].preferences.penumbra_executable = args.penumbra
    apply_settings(bpy.context.scene.penumbra, json.loads(args.settings))
    session = BakeSession(bpy.context, output_directory=os.path.abspath(args.output))
    try:
        exit_code = session.wait()
    except KeyboardInterrupt:
        session.cancel()
        raise
    for warning in session.finish(bpy.context, exit_code):
        print(f"warning: {warning}", file=sys.stderr)
    bpy.context.preferences.filepaths.save_version = 0  # no NAME.baked.blend1 beside it
    bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.baked), copy=True)  # saved whole, then renamed


def fail(message, exit_code):
    print(json.dumps({"event": "error", "message": message, "exit_code": exit_code}), file=sys.stderr, flush=True)
    sys.exit(exit_code)


def main():
    args = arguments()
    links = tempfile.mkdtemp(prefix="penumbra_batch_")
    try:
        enable_addon(args.addon, links)
        bake(args)
    except KeyboardInterrupt:
        fail("interrupted: nothing was written", 130)
    except Exception as error:  # the add-on's errors say what went wrong and why
        fail(str(error) or type(error).__name__, 1)
    finally:
        shutil.rmtree(links, ignore_errors=True)


main()
