"""Makes the pictures of docs/blender.md: the Cornell-like room baked by the add-on and rendered in
Eevee, and a screenshot of the Penumbra panel. Blender needs a window for both, so run it in one,
e.g. on a virtual display:

    BLENDER_USER_SCRIPTS=$(mktemp -d) xvfb-run -a -s "-screen 0 760x720x24" \
        blender --factory-startup -noaudio --enable-event-simulate --python tests/blender/readme_pictures.py -- \
        --addon ZIP --penumbra EXE --out docs/images
"""

import argparse
import math
import os
import sys
import traceback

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
    settings.target, settings.uv_source, settings.resolution = "BOTH", "SMART_PROJECT", 256  # one island per wall
    settings.oracle, settings.eps, settings.samples = "ceb", 0.005, 32
    bpy.ops.penumbra.bake("EXEC_DEFAULT")
    return scene


def render_in_eevee(scene, path):
    scene.render.engine = "BLENDER_EEVEE"
    scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 640, 640, 100
    scene.view_settings.view_transform, scene.view_settings.look = "Standard", "None"
    # Expose the picture as a camera would: the floor's mean radiosity at 0.3 before the view transform.
    floor = bpy.data.objects["Floor"].penumbra_result.mean_radiosity
    scene.view_settings.exposure = math.log2(0.3 / (sum(floor) / 3))
    camera = scene.camera
    camera.location, camera.data.angle = (0.0, -3.9, 1.0), math.radians(34)
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)


def screenshot_panel(path):
    """The Render tab in the window's largest area, scrolled down to the Penumbra panel."""
    window = bpy.context.window_manager.windows[0]
    area = max(window.screen.areas, key=lambda a: a.width * a.height)
    area.ui_type = "PROPERTIES"

    def scroll():  # once the editor has been drawn, its tabs exist
        area.spaces.active.context = "RENDER"
        for _ in range(40):  # the mouse wheel, over the editor (--enable-event-simulate)
            window.event_simulate("WHEELDOWNMOUSE", "PRESS", x=area.x + area.width // 2, y=area.y + area.height // 2)
        window.event_simulate("MOUSEMOVE", "NOTHING", x=area.x + area.width // 2, y=area.y + 8)  # no tooltip
        bpy.app.timers.register(take, first_interval=0.3)

    def take():
        with bpy.context.temp_override(window=window, area=area):
            bpy.ops.screen.screenshot_area(filepath=path)
        bpy.ops.wm.quit_blender()
    bpy.app.timers.register(scroll, first_interval=1.0)


def main():
    try:
        out = output_directory()
        harness.install_addon()
        scene = bake_the_room()
        render_in_eevee(scene, os.path.join(out, PICTURE))
        screenshot_panel(os.path.join(out, SCREENSHOT))
    except Exception:  # a timer's exception would leave the window open for ever
        traceback.print_exc()
        sys.exit(1)


bpy.context.preferences.view.show_splash = False  # read before the window opens
bpy.app.timers.register(main, first_interval=1.0)
