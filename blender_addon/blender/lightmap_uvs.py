"""The UV maps lightmaps are baked over: an existing map, or a 'Lightmap' map generated with
Lightmap Pack or Smart UV Project. A map the user made is never overwritten."""

import bpy
import numpy as np

from ..core.scene_export import ExportError

LIGHTMAP_UV_MAP = "Lightmap"
GUTTER_TEXELS = 3  # between islands, so that bilinear lookups stay inside an island's own texels


class UvChanges:
    """UV maps a bake created or regenerated, put back as they were when the bake does not finish."""

    def __init__(self):
        self.created = []   # (mesh name, map name)
        self.replaced = []  # (mesh name, map name, previous UVs)

    def restore(self):
        for mesh_name, map_name, uvs in self.replaced:
            layer = self.layer(mesh_name, map_name)
            if layer is not None:
                layer.data.foreach_set("uv", uvs)
        for mesh_name, map_name in self.created:
            layer = self.layer(mesh_name, map_name)
            if layer is not None:
                bpy.data.meshes[mesh_name].uv_layers.remove(layer)
        self.created, self.replaced = [], []

    @staticmethod
    def layer(mesh_name, map_name):
        mesh = bpy.data.meshes.get(mesh_name)
        return mesh.uv_layers.get(map_name) if mesh is not None else None


def existing_map(obj, wanted):
    layers = obj.data.uv_layers
    if wanted:
        if wanted not in layers:
            raise ExportError(f"object '{obj.name}' has no UV map '{wanted}'")
        return wanted
    render = next((layer.name for layer in layers if layer.active_render), None)
    if render is None:
        raise ExportError(f"object '{obj.name}' has no UV map: choose Lightmap Pack or Smart UV Project")
    return render


def generated_by_a_bake(mesh):
    return any(obj.data == mesh and obj.penumbra_result.generated_uv_map == LIGHTMAP_UV_MAP
               for obj in bpy.data.objects)


def unwrap(context, obj, method, side):
    """Runs the unwrap operator on OBJ alone, over its active UV map."""
    view_layer = context.view_layer
    for other in view_layer.objects:
        other.select_set(other == obj)
    view_layer.objects.active = obj
    margin = GUTTER_TEXELS / side
    if method == "LIGHTMAP_PACK":
        # Its margin is a percentage of the map on every side of each face: half the gutter each.
        bpy.ops.uv.lightmap_pack(PREF_CONTEXT="ALL_FACES", PREF_PACK_IN_ONE=False, PREF_NEW_UVLAYER=False,
                                 PREF_MARGIN_DIV=min(1.0, 50 * margin))
    else:
        bpy.ops.object.mode_set(mode="EDIT")
        bpy.ops.mesh.select_all(action="SELECT")
        bpy.ops.uv.smart_project(island_margin=margin)
        bpy.ops.object.mode_set(mode="OBJECT")


def prepare_uv_maps(context, objects, settings, side_of):
    """{object name: UV map} for OBJECTS, generating maps as the settings say; returns it with the
    UvChanges to undo. SIDE_OF(obj) is the object's lightmap side, for the islands' margin."""
    changes = UvChanges()
    maps, generated = {}, {}
    if settings.uv_source == "EXISTING":
        return {obj.name: existing_map(obj, settings.uv_map) for obj in objects}, generated, changes
    view_layer = context.view_layer
    selection = [obj for obj in view_layer.objects if obj.select_get()]
    active = view_layer.objects.active
    done = set()
    try:
        for obj in objects:
            mesh = obj.data
            maps[obj.name] = LIGHTMAP_UV_MAP
            layer = mesh.uv_layers.get(LIGHTMAP_UV_MAP)
            if layer is not None and not generated_by_a_bake(mesh) and mesh.name not in done:
                continue  # the user's own 'Lightmap' map
            generated[obj.name] = LIGHTMAP_UV_MAP
            if mesh.name in done:
                continue
            done.add(mesh.name)
            previous_active = mesh.uv_layers.active.name if mesh.uv_layers.active else None
            if layer is None:
                layer = mesh.uv_layers.new(name=LIGHTMAP_UV_MAP, do_init=False)
                if layer is None:
                    raise ExportError(f"mesh '{mesh.name}' has as many UV maps as Blender allows; "
                                      f"choose an existing map")
                changes.created.append((mesh.name, LIGHTMAP_UV_MAP))
            else:
                uvs = np.empty(2 * len(layer.data), dtype=np.float32)
                layer.data.foreach_get("uv", uvs)
                changes.replaced.append((mesh.name, LIGHTMAP_UV_MAP, uvs))
            mesh.uv_layers.active = mesh.uv_layers[LIGHTMAP_UV_MAP]
            unwrap(context, obj, settings.uv_source, side_of(obj))
            if previous_active is not None:
                mesh.uv_layers.active = mesh.uv_layers[previous_active]
    except BaseException:
        changes.restore()
        raise
    finally:
        for obj in view_layer.objects:
            obj.select_set(obj in selection)
        view_layer.objects.active = active
    return maps, generated, changes
