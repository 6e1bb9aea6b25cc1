"""Makes the pictures of docs/blender.md: the Cornell-like room baked by the add-on and rendered in
Eevee, and a screenshot of the Penumbra panel. Blender needs a window for both, so run it in one,
e.g. on a virtual display:

    xvfb-run -a -s "-screen 0 1400x1300x24" blender --factory-startup -noaudio \
        --python tests/blender/readme_pictures.py -- --addon ZIP --penumbra EXE --out docs/images
"""

import argparse
import math
import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(__file__))
import blender_harness as harness  # noqa: E402

PICTURE = "blender-eevee-bake.png"
SCREENSHOT = "blender-panel.png"


def output_directory():
    parser = argparse.ArgumentParser()
    parser.add_argument("--out", required=True)
    return os.path.abspath(parser.parse_known_args(sys.argv[sys.argv.index("--") + 1:])[0].out)


def bake_the_room():
    scene = harness.cornell_scene()
    light = bpy.data.objects["Light"].data
    light.size, light.energy = 0.3, 9.0  # softer shadows than the test's; Ke = 25 as there
    settings = scene.penumbra
    settings.target, settings.uv_source, settings.resolution = "BOTH", "LIGHTMAP_PACK", 256
    settings.oracle, settings.eps, settings.samples = "ceb", 0.01, 32
    bpy.ops.penumbra.bake("EXEC_DEFAULT")
    return scene


def render_in_eevee(scene, path):
    scene.render.engine = "BLENDER_EEVEE"
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 640, 640, 100
    scene.view_settings.view_transform, scene.view_settings.look = "Standard", "None"
    scene.view_settings.exposure = math.log2(25)  # the room's light is dim: show it as a camera would
    camera = scene.camera
    camera.location, camera.data.angle = (0.0, -3.9, 1.0), math.radians(34)
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)


def show_the_panel_first():
    """The Render tab lists the engine's panels first: put Penumbra's at the top for the picture."""
    panel = bpy.types.RENDER_PT_penumbra
    bpy.utils.unregister_class(panel)
    panel.bl_order = -1
    bpy.utils.register_class(panel)


def screenshot_panel(path):
    window = bpy.context.window_manager.windows[0]
    area = next(a for a in window.screen.areas if a.type == "PROPERTIES")
    area.spaces.active.context = "RENDER"
    bpy.context.scene.render.engine = "BLENDER_EEVEE"
    show_the_panel_first()

    def take():
        with bpy.context.temp_override(window=window, area=area):
            bpy.ops.screen.screenshot_area(filepath=path)
        bpy.ops.wm.quit_blender()
    bpy.app.timers.register(take, first_interval=2.0)


def main():
    out = output_directory()
    harness.install_addon()
    scene = bake_the_room()
    render_in_eevee(scene, os.path.join(out, PICTURE))
    screenshot_panel(os.path.join(out, SCREENSHOT))


bpy.app.timers.register(main, first_interval=1.0)
