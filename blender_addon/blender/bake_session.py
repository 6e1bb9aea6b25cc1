"""One bake from start to finish, shared by the modal operator and the synchronous one: export the
scene, run penumbra, then import its results, or put back what was changed when it does not finish."""

import os
import shutil
import tempfile
import time

import bpy

from ..core import lightmap_sizes, notices, penumbra_process, results, scene_export
from . import lightmap_uvs, results_import, scene_extract
from .preferences import addon_directory, preferences

SCENE_FILE = "scene.obj"
MARGIN_SIDE_FOR_DENSITY = 512  # a map's side is known only once it exists: space its islands for this


def results_directory(scene):
    """Beside the .blend when it is saved (images and the last bake stay with it), else temporary."""
    if bpy.data.filepath:
        stem = os.path.splitext(bpy.path.basename(bpy.data.filepath))[0]
        return bpy.path.abspath(f"//{stem}_penumbra")
    return os.path.join(bpy.app.tempdir or tempfile.gettempdir(), "penumbra")


def objects_in_scope(context, scope):
    return [obj for obj in context.view_layer.objects if scene_extract.takes_part(obj)
            and (scope == "VISIBLE" or obj.select_get())]


def size_settings(obj, settings):
    return obj.penumbra if obj.penumbra.override_size else settings


def requested_side(obj, settings, surface):
    own = size_settings(obj, settings)
    if own.size_mode == "RESOLUTION":
        return own.resolution
    area, uv_area = lightmap_sizes.surface_and_uv_area(surface)
    return lightmap_sizes.side_for_density(own.texel_density, area, uv_area)


class BakeSession:
    def __init__(self, context, output_directory=None):
        """OUTPUT_DIRECTORY: where penumbra writes its results (a batch's OUTPUT/NAME); by default a
        folder beside the .blend, named after the scene."""
        settings = context.scene.penumbra
        self.scene_name = context.scene.name
        executable = penumbra_process.find_executable(preferences(context).penumbra_executable,
                                                      addon_directory())
        in_scope = objects_in_scope(context, settings.scope)
        self.targets = [obj.name for obj in in_scope if obj.type == "MESH"]
        if not self.targets:
            raise scene_export.ExportError("No mesh to bake: select one, or set Scope to All Visible"
                                           if settings.scope == "SELECTED" else "No visible mesh to bake")
        self.vertex_colors = settings.target in ("VERTEX_COLORS", "BOTH")
        self.lightmaps = settings.target in ("LIGHTMAPS", "BOTH")
        self.on_adaptive_mesh = settings.vertex_color_destination == "ADAPTIVE"
        self.pack_images = settings.image_storage == "PACK" or not bpy.data.filepath
        self.image_directory = results_directory(context.scene)
        self.output_directory = output_directory or os.path.join(self.image_directory,
                                                                 bpy.path.clean_name(self.scene_name))
        self.found = notices.Notices()
        self.messages = []
        self.cancel_requested = False
        self.job_directory = tempfile.mkdtemp(prefix="penumbra_")
        self.uv_changes = lightmap_uvs.UvChanges()
        try:
            self._start(context, settings, executable, in_scope)
        except BaseException:
            self._abandon()
            raise

    def _start(self, context, settings, executable, in_scope):
        targets = [bpy.data.objects[name] for name in self.targets]
        self.uv_maps, self.generated_uv_maps = {}, {}
        if self.lightmaps:
            def margin_side(obj):
                own = size_settings(obj, settings)
                return own.resolution if own.size_mode == "RESOLUTION" else MARGIN_SIDE_FOR_DENSITY
            self.uv_maps, self.generated_uv_maps, self.uv_changes = lightmap_uvs.prepare_uv_maps(
                context, targets, settings, margin_side)
        extraction = scene_extract.extract_scene(context, {obj.name for obj in in_scope}, self.uv_maps, {})
        self.sides, self.resolution = {}, lightmap_sizes.MIN_SIDE
        if self.lightmaps:
            for obj in targets:
                self.sides[obj.name] = requested_side(obj, settings, self.surface(extraction, obj.name))
            self.resolution = lightmap_sizes.common_resolution(self.sides.values())
            for name, side in self.sides.items():
                surface = self.surface(extraction, name)
                surface.corner_uvs = surface.corner_uvs * lightmap_sizes.uv_scale(side, self.resolution)
                extraction.exported_uvs[name] = surface.corner_uvs
        self.extraction = extraction
        self.messages += extraction.scene.warnings
        obj_path = os.path.join(self.job_directory, SCENE_FILE)
        self.written = scene_export.write_scene(extraction.scene, obj_path)
        options = penumbra_process.BakeOptions(
            oracle=settings.oracle, eps=settings.eps, T=settings.T, weighted_links=settings.weighted_links,
            samples=settings.samples,
            vertex_colors=self.vertex_colors,
            lightmaps=self.lightmaps, lightmap_resolution=self.resolution, threads=settings.threads)
        os.makedirs(os.path.dirname(self.output_directory), exist_ok=True)
        self.process = penumbra_process.PenumbraProcess(
            penumbra_process.bake_command(executable, obj_path, self.output_directory, options))

    @staticmethod
    def surface(extraction, name):
        return extraction.scene.surfaces[extraction.surface_of[name]]

    @property
    def progress(self):
        return self.process.progress

    @property
    def exported_uvs(self):
        return self.extraction.exported_uvs

    def written_name(self, object_name):
        return self.written.object_names[self.extraction.surface_of[object_name]]

    def explain(self, message):
        return self.written.explain(message, self.extraction.scene)

    def poll(self):
        return self.process.poll()

    def wait(self, report_progress=None):
        """Runs to the end, calling REPORT_PROGRESS(status) when the phase changes."""
        phase = None
        while True:
            code = self.process.poll()
            if code is not None:
                return code
            if report_progress is not None and self.progress.phase != phase:
                phase = self.progress.phase
                report_progress(self.progress.status())
            time.sleep(0.05)

    def cancel(self):
        """Stops penumbra and puts back what the bake changed; returns penumbra's exit status."""
        exit_code = self.process.cancel()
        self._abandon()
        return exit_code

    def _abandon(self):
        self.uv_changes.restore()
        shutil.rmtree(self.job_directory, ignore_errors=True)

    def finish(self, context, exit_code):
        """Imports the results of a finished process; returns the warnings for the user."""
        if exit_code != 0:
            self._abandon()
            raise penumbra_process.PenumbraError(self.explain(self.process.failure(exit_code)))
        try:
            output = self.output_directory
            self.means = results.object_means(results.read_json(os.path.join(output, "stats.json")))
            gltf = os.path.join(output, "mesh.gltf")
            exposure = penumbra_process.DISPLAY_EXPOSURE
            self.adaptive_meshes = results.read_gltf_meshes(gltf, exposure) if self.vertex_colors else {}
            lightmapped = os.path.join(output, SCENE_FILE.replace(".obj", "_lightmapped.obj"))
            self.lightmaps_by_name = results.read_lightmaps(lightmapped) if self.lightmaps else {}
            warnings = self.messages + [self.explain(w) for w in self.progress.warnings]
            warnings += results_import.import_results(context, self)
        except BaseException:
            self._abandon()
            raise
        context.scene.penumbra.bake_directory = (bpy.path.relpath(self.output_directory) if bpy.data.filepath
                                                 else self.output_directory)
        shutil.rmtree(self.job_directory, ignore_errors=True)
        return warnings
