"""The visible scene as Penumbra's ExportScene: evaluated meshes (modifiers applied) in world space,
their materials, and area lights as emitter polygons."""

import numpy as np

from ..core import notices, scene_export
from ..core.scene_export import ExportError, ExportScene, Surface
from . import materials

GEOMETRY_TYPES = {"MESH", "CURVE", "SURFACE", "FONT", "META"}
LIGHT_NOTICES = {"POINT": notices.POINT_LIGHTS, "SPOT": notices.SPOT_LIGHTS, "SUN": notices.SUN_LIGHTS}
FULL_SPREAD = 3.14159  # radians, a hair below Cycles' default, pi


def takes_part(obj):
    return obj.visible_get() and not obj.hide_render


def original_slot_materials(obj):
    """The materials of the object's slots as they were before a bake put its own on show."""
    result = obj.penumbra_result
    shown = []
    for index, slot in enumerate(obj.material_slots):
        if result.baked and index < len(result.slots):
            record = result.slots[index]
            if record.link == "OBJECT":
                shown.append(record.material)
            else:
                shown.append(obj.data.materials[index] if index < len(obj.data.materials) else None)
        else:
            shown.append(slot.material)
    return shown


def foreach(collection, attribute, count, dtype, width=1):
    values = np.empty(count * width, dtype=dtype)
    collection.foreach_get(attribute, values)
    return values.reshape(-1, width) if width > 1 else values


def mesh_faces(mesh):
    """(face sizes, corner loops, face polygons): triangles and quads as they are, larger polygons
    as Blender's own triangles (Penumbra would triangulate them otherwise, perhaps differently)."""
    count = len(mesh.polygons)
    loop_start = foreach(mesh.polygons, "loop_start", count, np.int64)
    loop_total = foreach(mesh.polygons, "loop_total", count, np.int64)
    small = np.flatnonzero(loop_total <= 4)
    sizes = loop_total[small]
    within = np.arange(sizes.sum()) - np.repeat(np.cumsum(sizes) - sizes, sizes)
    corners = np.repeat(loop_start[small], sizes) + within
    polygons = small
    if len(small) < count:
        mesh.calc_loop_triangles()
        triangles = len(mesh.loop_triangles)
        triangle_loops = foreach(mesh.loop_triangles, "loops", triangles, np.int64, 3)
        triangle_polygon = foreach(mesh.loop_triangles, "polygon_index", triangles, np.int64)
        large = loop_total[triangle_polygon] > 4
        sizes = np.concatenate([sizes, np.full(large.sum(), 3)])
        corners = np.concatenate([corners, triangle_loops[large].ravel()])
        polygons = np.concatenate([polygons, triangle_polygon[large]])
    return sizes, corners, polygons


def reversed_faces(sizes, corners):
    """The corners of every face in the opposite order (a mirroring transform turned them over)."""
    starts = np.repeat(np.cumsum(sizes) - sizes, sizes)
    within = np.arange(len(corners)) - starts
    return corners[starts + np.repeat(sizes, sizes) - 1 - within]


class SceneExtraction:
    """Builds the ExportScene; remembers which surface is which object and the UVs it was given."""

    def __init__(self):
        self.scene = ExportScene()
        self.found = notices.Notices()
        self.surface_of = {}      # object name -> index into scene.surfaces
        self.exported_uvs = {}    # object name -> the UVs written for it
        self._material_index = {}

    def material_index(self, material):
        key = material.name if material is not None else None
        if key not in self._material_index:
            self._material_index[key] = self.scene.add_material(
                materials.penumbra_material(material, self.found, self.scene.warnings))
        return self._material_index[key]

    def add_object(self, obj, depsgraph, uv_map=None, uv_scale=1.0):
        evaluated = obj.evaluated_get(depsgraph)
        mesh = evaluated.to_mesh()
        try:
            sizes, corners, polygons = mesh_faces(mesh)
            if len(sizes) == 0:
                return
            loop_vertex = foreach(mesh.loops, "vertex_index", len(mesh.loops), np.int64)
            slot_of_polygon = foreach(mesh.polygons, "material_index", len(mesh.polygons), np.int64)
            positions = foreach(mesh.vertices, "co", len(mesh.vertices), np.float64, 3)
            uvs = None
            if uv_map is not None:
                layer = mesh.uv_layers.get(uv_map)
                if layer is None:
                    raise ExportError(f"object '{obj.name}': its evaluated mesh has no UV map '{uv_map}' "
                                      f"(a modifier removed it?)")
                uvs = foreach(layer.data, "uv", len(mesh.loops), np.float64, 2) * uv_scale
        finally:
            evaluated.to_mesh_clear()
        matrix = np.array(obj.matrix_world, dtype=float)
        if np.linalg.det(matrix[:3, :3]) < 0:
            corners = reversed_faces(sizes, corners)
        slots = [self.material_index(material) for material in original_slot_materials(obj)] or [
            self.material_index(None)]
        face_slot = np.minimum(slot_of_polygon[polygons], len(slots) - 1)
        surface = Surface(obj.name, positions @ matrix[:3, :3].T + matrix[:3, 3], sizes, loop_vertex[corners],
                          np.array(slots)[face_slot], None if uvs is None else uvs[corners])
        self.surface_of[obj.name] = len(self.scene.surfaces)
        if uvs is not None:
            self.exported_uvs[obj.name] = surface.corner_uvs
        self.scene.surfaces.append(surface)

    def add_light(self, obj):
        light = obj.data
        if light.type != "AREA":
            self.found.add(LIGHT_NOTICES[light.type], obj.name)
            return
        if getattr(light, "spread", FULL_SPREAD) < FULL_SPREAD:
            self.found.add(notices.LIGHT_SPREAD, obj.name)
        scene_export.add_area_light(self.scene, obj.name, light.shape, light.size, light.size_y,
                                    np.array(obj.matrix_world), tuple(light.color), light.energy)

    def add_world(self, world):
        if world is None:
            return
        if not world.use_nodes or world.node_tree is None:
            if max(world.color) > 0:
                self.found.add(notices.WORLD_LIGHT, world.name)
            return
        for node in world.node_tree.nodes:
            if node.type == "BACKGROUND" and node.outputs[0].is_linked:
                colour, strength = node.inputs["Color"], node.inputs["Strength"]
                if (colour.is_linked or max(colour.default_value[:3]) > 0) and (
                        strength.is_linked or strength.default_value > 0):
                    self.found.add(notices.WORLD_LIGHT, world.name)


def extract_scene(context, in_scope, uv_maps, uv_scales):
    """The ExportScene of every visible object; objects in UV_MAPS ({name: UV map}) are written with
    that map's UVs times UV_SCALES[name]. IN_SCOPE names the objects the user asked results for."""
    extraction = SceneExtraction()
    depsgraph = context.evaluated_depsgraph_get()
    for obj in context.view_layer.objects:
        if not takes_part(obj):
            continue
        if obj.instance_type != "NONE" and (obj.instance_type != "COLLECTION" or obj.instance_collection):
            extraction.found.add(notices.INSTANCES, obj.name)
        if obj.type == "LIGHT":
            extraction.add_light(obj)
        elif obj.type in GEOMETRY_TYPES:
            if obj.type != "MESH" and obj.name in in_scope:
                extraction.found.add(notices.NOT_MESHES, obj.name)
            extraction.add_object(obj, depsgraph, uv_maps.get(obj.name), uv_scales.get(obj.name, 1.0))
    extraction.add_world(context.scene.world)
    extraction.scene.warnings += extraction.found.messages()
    if not extraction.scene.emits():
        raise ExportError("Nothing emits light: add an area light, or an emissive material (Emission "
                          "shader or Principled emission) to a visible mesh")
    return extraction
