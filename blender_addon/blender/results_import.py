"""Puts a bake's results on the objects, and takes them away again (Clear), leaving the user's own
data as it was: materials are shown through object-linked slots, and every addition is recorded in
object.penumbra_result."""

import os
import shutil

import bpy
import numpy as np
from mathutils.bvhtree import BVHTree

from ..core import exr, lightmap_sizes, notices
from ..core.results import baked_over
from .scene_extract import foreach

ATTRIBUTE = "Penumbra"
ADAPTIVE_COLLECTION = "Penumbra"
SUFFIX = "_penumbra"


def linear_colorspace():
    """The name of linear Rec.709 in this Blender's colour management (3.x 'Linear', 4.x renamed)."""
    names = {item.identifier for item in
             bpy.types.ColorManagedInputColorspaceSettings.bl_rna.properties["name"].enum_items}
    return next(name for name in ("Linear Rec.709", "Linear") if name in names)


# --- Clear -----------------------------------------------------------------------------------------

def restore_slots(obj):
    result = obj.penumbra_result
    for slot, record in zip(obj.material_slots, result.slots):
        slot.link = "OBJECT"
        slot.material = record.material
        slot.link = record.link
    result.slots.clear()
    if result.added_slot and len(obj.data.materials) > 0 and obj.data.materials[-1] is None:
        obj.data.materials.pop()
    result.added_slot = False


def remove_adaptive_object(obj):
    result = obj.penumbra_result
    adaptive = result.adaptive_object
    if adaptive is not None:
        mesh = adaptive.data
        shown = [material for material in mesh.materials if material is not None]
        bpy.data.objects.remove(adaptive)
        if mesh.users == 0:
            bpy.data.meshes.remove(mesh)
        for material in shown:
            if material.users == 0:
                bpy.data.materials.remove(material)
        obj.hide_render = result.was_hidden_render
        if obj.name in bpy.context.view_layer.objects:
            obj.hide_set(result.was_hidden)
    result.adaptive_object = None
    collection = bpy.data.collections.get(ADAPTIVE_COLLECTION)
    if collection is not None and len(collection.all_objects) == 0:
        bpy.data.collections.remove(collection)


def clear_results(obj, keep_uv_map=False):
    """Removes what a bake added to OBJ; KEEP_UV_MAP keeps a generated UV map (a rebake uses it)."""
    result = obj.penumbra_result
    if not result.baked:
        return
    restore_slots(obj)
    material, result.display_material = result.display_material, None
    if material is not None and material.users == 0:
        bpy.data.materials.remove(material)
    image, result.image = result.image, None
    if image is not None:
        bpy.data.images.remove(image)
    if result.has_attribute and obj.type == "MESH":
        attribute = obj.data.color_attributes.get(ATTRIBUTE)
        if attribute is not None:
            obj.data.color_attributes.remove(attribute)
    result.has_attribute = False
    remove_adaptive_object(obj)
    if result.generated_uv_map and not keep_uv_map:
        layer = obj.data.uv_layers.get(result.generated_uv_map)
        if layer is not None:
            obj.data.uv_layers.remove(layer)
        result.generated_uv_map = ""
    result.uv_map = ""
    result.mean_radiosity = (0.0, 0.0, 0.0)
    result.baked = False


# --- Vertex colours --------------------------------------------------------------------------------

def world_points(matrix, points):
    m = np.array(matrix, dtype=float)
    return points @ m[:3, :3].T + m[:3, 3]


def world_normals(matrix, normals):
    m = np.array(matrix, dtype=float)[:3, :3]
    turned = normals @ np.linalg.inv(m)  # the inverse transpose keeps normals normal to the faces
    return turned / np.maximum(np.linalg.norm(turned, axis=1, keepdims=True), 1e-300)


def corner_points(obj, depsgraph):
    """World positions of the original mesh's corners, and their faces' normals where the evaluated
    mesh still has the same corners (else None: a modifier changed the topology)."""
    original = obj.data
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        same = len(mesh.loops) == len(original.loops) and len(mesh.polygons) == len(original.polygons)
        source = mesh if same else original
        loops = len(source.loops)
        positions = foreach(source.vertices, "co", len(source.vertices), np.float64, 3)
        corner_vertex = foreach(source.loops, "vertex_index", loops, np.int64)
        normals = None
        if same:
            polygon_normals = foreach(source.polygons, "normal", len(source.polygons), np.float64, 3)
            loop_total = foreach(source.polygons, "loop_total", len(source.polygons), np.int64)
            normals = world_normals(obj.matrix_world, np.repeat(polygon_normals, loop_total, axis=0))
    finally:
        evaluated.to_mesh_clear()
    return world_points(obj.matrix_world, positions[corner_vertex]), normals


def sample_adaptive_mesh(adaptive, points, normals):
    """Radiosity at POINTS on the adaptive mesh, from the nearest triangle facing like NORMALS."""
    tree = BVHTree.FromPolygons(adaptive.positions.tolist(), adaptive.triangles.tolist(), all_triangles=True)
    extent = np.ptp(adaptive.positions, axis=0).max() if len(adaptive.positions) else 1.0
    reach = 1e-4 * extent
    triangle = np.zeros(len(points), dtype=np.int64)
    location = np.array(points, dtype=float)
    for index, point in enumerate(points):
        best = None
        if normals is not None:
            hits = tree.find_nearest_range(point, reach)
            if hits:
                best = max(hits, key=lambda hit: (round(np.dot(hit[1], normals[index]), 3), -hit[3]))
        if best is None:
            best = tree.find_nearest(point)
        if best[2] is not None:
            location[index], triangle[index] = best[0], best[2]
    corners = adaptive.positions[adaptive.triangles[triangle]]
    weights = barycentric(corners, location)
    return np.einsum("nk,nkc->nc", weights, adaptive.radiosity[adaptive.triangles[triangle]])


def barycentric(corners, points):
    """Weights (n, 3) of POINTS in triangles CORNERS (n, 3, 3), clipped to the triangle."""
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    v0, v1, v2 = b - a, c - a, points - a
    d00, d01, d11 = (v0 * v0).sum(1), (v0 * v1).sum(1), (v1 * v1).sum(1)
    d20, d21 = (v2 * v0).sum(1), (v2 * v1).sum(1)
    denominator = np.where(np.abs(d00 * d11 - d01 * d01) > 0, d00 * d11 - d01 * d01, 1.0)
    v = (d11 * d20 - d01 * d21) / denominator
    w = (d00 * d21 - d01 * d20) / denominator
    weights = np.clip(np.stack([1 - v - w, v, w], axis=1), 0.0, None)
    return weights / np.maximum(weights.sum(1, keepdims=True), 1e-300)


def add_corner_attribute(obj, depsgraph, adaptive):
    points, normals = corner_points(obj, depsgraph)
    radiosity = sample_adaptive_mesh(adaptive, points, normals)
    attribute = obj.data.color_attributes.new(ATTRIBUTE, "FLOAT_COLOR", "CORNER")
    rgba = np.concatenate([radiosity, np.ones((len(radiosity), 1))], axis=1).astype(np.float32)
    attribute.data.foreach_set("color", rgba.ravel())
    obj.penumbra_result.has_attribute = True


def add_adaptive_object(context, obj, adaptive):
    """A new object holding Penumbra's adaptive mesh with its vertex colours, shown instead of OBJ."""
    mesh = bpy.data.meshes.new(obj.name + SUFFIX)
    mesh.from_pydata(adaptive.positions.tolist(), [], adaptive.triangles.tolist())
    attribute = mesh.color_attributes.new(ATTRIBUTE, "FLOAT_COLOR", "POINT")
    rgba = np.concatenate([adaptive.radiosity, np.ones((len(adaptive.radiosity), 1))], axis=1)
    attribute.data.foreach_set("color", rgba.astype(np.float32).ravel())
    holder = bpy.data.objects.new(obj.name + SUFFIX, mesh)
    collection = bpy.data.collections.get(ADAPTIVE_COLLECTION)
    if collection is None:
        collection = bpy.data.collections.new(ADAPTIVE_COLLECTION)
        context.scene.collection.children.link(collection)
    collection.objects.link(holder)
    result = obj.penumbra_result
    result.adaptive_object = holder
    result.was_hidden, result.was_hidden_render = obj.hide_get(), obj.hide_render
    obj.hide_set(True)
    obj.hide_render = True
    holder.data.materials.append(display_material(holder.name, attribute=True))
    return holder


# --- Lightmaps -------------------------------------------------------------------------------------

def load_lightmap(obj, lightmap_file, side, resolution, destination, pack):
    """The image '<object>_penumbra': the object's SIDE x SIDE corner of Penumbra's lightmap, linear
    float, written to DESTINATION and then packed or kept there."""
    name = obj.name + SUFFIX
    path = os.path.join(destination, bpy.path.clean_name(name) + ".exr")
    os.makedirs(destination, exist_ok=True)
    if side == resolution:
        shutil.copyfile(lightmap_file, path)
    else:
        whole = bpy.data.images.load(lightmap_file, check_existing=False)
        try:
            whole.colorspace_settings.name = linear_colorspace()
            pixels = np.empty(resolution * resolution * 4, dtype=np.float32)
            whole.pixels.foreach_get(pixels)
        finally:
            bpy.data.images.remove(whole)
        exr.write_rgb_exr(path, lightmap_sizes.crop(pixels.reshape(resolution, resolution, 4), side))
    image = bpy.data.images.load(path, check_existing=False)
    image.name = name
    image.colorspace_settings.name = linear_colorspace()
    if pack:
        image.pack()
    else:
        image.filepath = bpy.path.relpath(path) if bpy.data.filepath else path
    obj.penumbra_result.image = image
    return image


# --- Display ---------------------------------------------------------------------------------------

def display_material(name, uv_map=None, image=None, attribute=False):
    """Emission of the baked radiosity: Eevee and Cycles both show it as it was baked."""
    material = bpy.data.materials.new(name)
    material.use_nodes = True
    nodes, links = material.node_tree.nodes, material.node_tree.links
    nodes.clear()
    output = nodes.new("ShaderNodeOutputMaterial")
    emission = nodes.new("ShaderNodeEmission")
    emission.inputs["Strength"].default_value = 1.0
    links.new(emission.outputs["Emission"], output.inputs["Surface"])
    if image is not None:
        uv = nodes.new("ShaderNodeUVMap")
        uv.uv_map = uv_map
        texture = nodes.new("ShaderNodeTexImage")
        texture.image, texture.interpolation, texture.extension = image, "Linear", "EXTEND"
        links.new(uv.outputs["UV"], texture.inputs["Vector"])
        links.new(texture.outputs["Color"], emission.inputs["Color"])
        uv.location, texture.location = (-600, 0), (-350, 0)
    elif attribute:
        colour = nodes.new("ShaderNodeVertexColor")
        colour.layer_name = ATTRIBUTE
        links.new(colour.outputs["Color"], emission.inputs["Color"])
        colour.location = (-300, 0)
    output.location = (250, 0)
    return material


def show_material(obj, material):
    """Puts MATERIAL in every slot through object links, recording each slot as it was."""
    result = obj.penumbra_result
    if len(obj.material_slots) == 0:
        obj.data.materials.append(None)
        result.added_slot = True
    result.slots.clear()
    for slot in obj.material_slots:
        record = result.slots.add()
        record.link = slot.link
        slot.link = "OBJECT"
        record.material = slot.material
        slot.material = material
    result.display_material = material


# --- A whole bake ----------------------------------------------------------------------------------

def import_object(context, obj, bake, depsgraph):
    """Results of one target object; returns warnings."""
    warnings = []
    written = bake.written_name(obj.name)
    result = obj.penumbra_result
    clear_results(obj, keep_uv_map=True)
    result.baked = True
    result.mean_radiosity = bake.means.get(written, (0.0, 0.0, 0.0))
    result.generated_uv_map = bake.generated_uv_maps.get(obj.name, result.generated_uv_map)
    adaptive_holder = None
    if bake.vertex_colors:
        adaptive = bake.adaptive_meshes.get(written)
        if adaptive is None:
            warnings.append(f"object '{obj.name}': Penumbra returned no surface for it")
        elif bake.on_adaptive_mesh or obj.data.users > 1:
            if not bake.on_adaptive_mesh:
                bake.found.add(notices.SHARED_MESHES, obj.name)
            adaptive_holder = add_adaptive_object(context, obj, adaptive)
        else:
            add_corner_attribute(obj, depsgraph, adaptive)
    image = None
    if bake.lightmaps:
        lightmap = bake.lightmaps_by_name.get(written)
        if lightmap is None or not baked_over(lightmap, bake.exported_uvs[obj.name]):
            warnings.append(f"object '{obj.name}': its UV map '{bake.uv_maps[obj.name]}' overlaps itself or "
                            f"leaves [0, 1], so it has no lightmap: fix the map or generate one")
        else:
            destination = bake.job_directory if bake.pack_images else bake.image_directory
            image = load_lightmap(obj, lightmap.file, bake.sides[obj.name], bake.resolution,
                                  destination, bake.pack_images)
            result.uv_map = bake.uv_maps[obj.name]
    if image is not None:
        show_material(obj, display_material(obj.name + SUFFIX, result.uv_map, image))
    elif result.has_attribute:
        show_material(obj, display_material(obj.name + SUFFIX, attribute=True))
    if adaptive_holder is not None and image is not None:
        warnings.append(f"object '{obj.name}': its lightmap is on the original object, hidden behind "
                        f"'{adaptive_holder.name}'")
    return warnings


def import_results(context, bake):
    """Results of every target of BAKE (a finished bake_session.BakeSession); returns warnings."""
    depsgraph = context.evaluated_depsgraph_get()
    warnings = []
    for name in bake.targets:
        obj = bpy.data.objects.get(name)
        if obj is None:
            warnings.append(f"object '{name}' was removed during the bake")
            continue
        warnings += import_object(context, obj, bake, depsgraph)
    return warnings + bake.found.messages()


def clear_scene(scene):
    for obj in scene.objects:
        clear_results(obj)
