"""The Bake button as a user meets it, in a Blender window: the modal bake reports its progress, Esc
ends it and leaves the scene as it was, a bake that runs to the end brings its results, and Ctrl+Z
takes them back. Blender opens a window, so run it on a display (a virtual one will do):

    BLENDER_USER_SCRIPTS=$(mktemp -d) xvfb-run -a blender --factory-startup -noaudio \
        --enable-event-simulate --python tests/blender/modal_bake_window.py -- --addon ZIP --penumbra EXE
"""

import os
import shutil
import sys
import traceback

import bpy

sys.path.insert(0, os.path.dirname(__file__))
import blender_harness as harness  # noqa: E402

TICK = 0.1  # seconds between the checks, each a timer step while Blender's event loop runs


class Steps:
    """A test as timer steps: each returns the next step, or None at the end."""
    failures = []
    before = None
    statuses = []

    @staticmethod
    def check(condition, message):
        if not condition:
            Steps.failures.append(message)
            print(f"FAIL: {message}")

    @staticmethod
    def window():
        return bpy.context.window_manager.windows[0]

    @staticmethod
    def running():
        return harness.addon_module("blender.operators").RunningBake.session

    @staticmethod
    def invoke():
        window = Steps.window()
        with bpy.context.temp_override(window=window, area=window.screen.areas[0]):
            return bpy.ops.penumbra.bake("INVOKE_DEFAULT")


def start_a_slow_bake():
    harness.install_addon()
    scene = harness.small_scene()
    scene.penumbra.target, scene.penumbra.eps = "BOTH", 1e-6  # far from done when Esc comes
    Steps.before = harness.scene_state()
    Steps.check(Steps.invoke() == {"RUNNING_MODAL"}, "the bake runs as a modal operator")
    return press_esc_once_penumbra_reports


def press_esc_once_penumbra_reports():
    session = Steps.running()
    if session is None or session.progress.phase == "starting":
        return press_esc_once_penumbra_reports if session is not None else fail("the bake stopped by itself")
    Steps.statuses.append(session.progress.status())
    Steps.window().event_simulate("ESC", "PRESS")
    return after_esc


def after_esc():
    Steps.check(Steps.running() is None, "Esc ended the bake")
    Steps.check(harness.scene_state() == Steps.before, "the scene is as it was before the bake")
    bpy.context.scene.penumbra.eps = 0.05
    bpy.ops.ed.undo_push(message="before the bake")
    Steps.before = harness.scene_state()
    Steps.check(Steps.invoke() == {"RUNNING_MODAL"}, "the second bake runs as a modal operator")
    return wait_for_the_end


def wait_for_the_end():
    session = Steps.running()
    if session is not None:
        Steps.statuses.append(session.progress.status())
        return wait_for_the_end
    baked = sorted(obj.name for obj in bpy.data.objects if obj.penumbra_result.baked)
    Steps.check(baked == ["Block", "Floor"], f"both meshes have results, not {baked}")
    Steps.check(any("%" in status for status in Steps.statuses), f"progress was reported: {Steps.statuses}")
    bpy.ops.ed.undo()
    return after_undo


def after_undo():
    Steps.check(harness.scene_state() == Steps.before, "Ctrl+Z takes the bake back")
    return None


def fail(message):
    Steps.check(False, message)
    return None


def run_steps(step):
    def tick():
        nonlocal step
        try:
            step = step()
        except Exception:
            traceback.print_exc()
            Steps.failures.append("an exception")
            step = None
        if step is None:
            print(f"progress seen: {Steps.statuses[:3]} ... {Steps.statuses[-2:]}")
            print("modal_bake_window:", "FAILED " + "; ".join(Steps.failures) if Steps.failures else "OK")
            sys.stdout.flush()
            shutil.rmtree(bpy.app.tempdir, ignore_errors=True)  # os._exit skips Blender's clean-up
            os._exit(1 if Steps.failures else 0)  # sys.exit in a timer does not end Blender
        return TICK
    bpy.app.timers.register(tick, first_interval=1.0)


bpy.context.preferences.view.show_splash = False
run_steps(start_a_slow_bake)
