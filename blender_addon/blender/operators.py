"""Bake (modal with a timer; synchronous in background mode or from scripts), Cancel, Clear and
Export to POV-Ray. They stay thin: the work is in bake_session, results_import and the core."""

import math
import os
import shutil
import subprocess

import bpy

from ..core.penumbra_process import PenumbraError
from ..core.pov_scene import PovError, render_command, write_pov_scene
from ..core.results import ResultError
from ..core.scene_export import ExportError
from . import results_import
from .bake_session import BakeSession
from .preferences import preferences

EXPECTED_ERRORS = (PenumbraError, ExportError, ResultError, PovError, OSError)
POLL_SECONDS = 0.2


class RunningBake:
    """The bake under way, if any: one at a time, for the panel and the Cancel button."""
    session = None


def report_warnings(operator, warnings):
    for warning in warnings:
        operator.report({"WARNING"}, warning)


def redraw_properties(context):
    for window in context.window_manager.windows:
        for area in window.screen.areas:
            if area.type == "PROPERTIES":
                area.tag_redraw()


class PENUMBRA_OT_bake(bpy.types.Operator):
    """Bake the scene's diffuse light with Penumbra"""
    bl_idname = "penumbra.bake"
    bl_label = "Bake"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT" and RunningBake.session is None

    def execute(self, context):
        try:
            session = BakeSession(context)
            exit_code = session.wait(report_progress=lambda status: print(f"Penumbra: {status}"))
            warnings = session.finish(context, exit_code)
        except EXPECTED_ERRORS as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        report_warnings(self, warnings)
        self.report({"INFO"}, f"Penumbra baked {len(session.targets)} objects")
        return {"FINISHED"}

    def invoke(self, context, event):
        if bpy.app.background:
            return self.execute(context)
        try:
            RunningBake.session = BakeSession(context)
        except EXPECTED_ERRORS as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self._timer = context.window_manager.event_timer_add(POLL_SECONDS, window=context.window)
        context.window_manager.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        session = RunningBake.session
        if event.type == "ESC" or session.cancel_requested:
            session.cancel()
            self.end(context)
            self.report({"INFO"}, "Penumbra bake cancelled; the scene is as it was")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        exit_code = session.poll()
        context.workspace.status_text_set(f"Penumbra: {session.progress.status()}   (Esc to cancel)")
        redraw_properties(context)
        if exit_code is None:
            return {"RUNNING_MODAL"}
        self.end(context)
        try:
            warnings = session.finish(context, exit_code)
        except EXPECTED_ERRORS as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        report_warnings(self, warnings)
        self.report({"INFO"}, f"Penumbra baked {len(session.targets)} objects")
        return {"FINISHED"}

    def end(self, context):
        context.window_manager.event_timer_remove(self._timer)
        context.workspace.status_text_set(None)
        RunningBake.session = None
        redraw_properties(context)


class PENUMBRA_OT_cancel(bpy.types.Operator):
    """Stop the bake under way and leave the scene as it was"""
    bl_idname = "penumbra.cancel"
    bl_label = "Cancel"

    @classmethod
    def poll(cls, context):
        return RunningBake.session is not None

    def execute(self, context):
        RunningBake.session.cancel_requested = True
        return {"FINISHED"}


class PENUMBRA_OT_clear(bpy.types.Operator):
    """Remove every bake result from the scene's objects and show their own materials again"""
    bl_idname = "penumbra.clear"
    bl_label = "Clear"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.mode == "OBJECT" and RunningBake.session is None

    def execute(self, context):
        results_import.clear_scene(context.scene)
        return {"FINISHED"}


def camera_view(scene):
    """(position, direction, up, vertical field of view in degrees) of the scene's camera."""
    camera = scene.camera
    if camera is None or camera.type != "CAMERA":
        raise PovError("The scene has no camera to export")
    if camera.data.type != "PERSP":
        raise PovError(f"camera '{camera.name}' is not a perspective camera")
    matrix = camera.matrix_world.normalized()
    frame = camera.data.view_frame(scene=scene)  # corners at z = -distance, in the camera's frame
    half_height = max(abs(corner.y) for corner in frame)
    distance = abs(frame[0].z)
    fov = math.degrees(2 * math.atan2(half_height, distance))
    return (tuple(matrix.translation), tuple(matrix.to_3x3().col[2] * -1), tuple(matrix.to_3x3().col[1]), fov)


class PENUMBRA_OT_export_pov(bpy.types.Operator):
    """Write the last bake as a POV-Ray scene seen from the scene's camera, and render it"""
    bl_idname = "penumbra.export_pov"
    bl_label = "Export to POV-Ray"

    def execute(self, context):
        scene, settings = context.scene, context.scene.penumbra
        render = scene.render
        width = max(1, render.resolution_x * render.resolution_percentage // 100)
        height = max(1, render.resolution_y * render.resolution_percentage // 100)
        aspect = width * render.pixel_aspect_x / (height * render.pixel_aspect_y)
        destination = bpy.path.abspath(settings.pov_directory)
        try:
            path = write_pov_scene(bpy.path.abspath(settings.bake_directory), destination,
                                   camera_view(scene), width, height, aspect)
            if settings.pov_render:
                self.render(context, destination, width, height)
        except EXPECTED_ERRORS as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"Wrote {path}" + (" and scene.png" if settings.pov_render else ""))
        return {"FINISHED"}

    @staticmethod
    def render(context, directory, width, height):
        povray = preferences(context).povray_executable or shutil.which("povray")
        if not povray:
            raise PovError("POV-Ray is not on PATH: set its path in Preferences > Add-ons > Penumbra")
        run = subprocess.run(render_command(povray, width, height), cwd=directory, capture_output=True,
                             text=True, errors="replace")
        if run.returncode != 0 or not os.path.isfile(os.path.join(directory, "scene.png")):
            raise PovError(f"POV-Ray failed ({run.returncode}): {run.stderr.strip()[-300:]}")


classes = (PENUMBRA_OT_bake, PENUMBRA_OT_cancel, PENUMBRA_OT_clear, PENUMBRA_OT_export_pov)
