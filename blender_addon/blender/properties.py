"""Settings saved with the .blend: scene.penumbra, object.penumbra (per-object lightmap size) and
object.penumbra_result (what a bake added to the object, so that Clear can take it all away)."""

import bpy
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, FloatProperty,
                       FloatVectorProperty, IntProperty, PointerProperty, StringProperty)

SIZE_MODES = [
    ("RESOLUTION", "Resolution", "Each lightmap is this many texels a side"),
    ("DENSITY", "Texel Density", "Texels per unit of length on the surface"),
]


class PenumbraSceneSettings(bpy.types.PropertyGroup):
    oracle: EnumProperty(
        name="Oracle", description="Refinement criterion", default="tebw",
        items=[("ceb", "CEB", "Conservative error bound"),
               ("teb", "TEB", "Tighter error bound"),
               ("cebw", "CEBW", "Conservative bound, penumbra-weighted"),
               ("tebw", "TEBW", "Tighter bound, penumbra-weighted"),
               ("bf", "BF", "Hanrahan's brightness-weighted form factor")])
    eps: FloatProperty(
        name="Feps", description="A link is accepted when the oracle's error bound is at most this",
        default=0.004, min=1e-6, max=1.0, precision=4, step=0.1)
    T: FloatProperty(
        name="T", description="Penumbra weight T in W = T V(1-V) + 1 (weighted oracles)",
        default=45.0, min=0.0, max=1000.0)
    weighted_links: EnumProperty(
        name="Weighted Links", description="The links whose bound the penumbra weight multiplies (weighted oracles)",
        default="emitters",
        items=[("emitters", "Lamps' Links", "Only links from lamps, whose shadows the weight measures (the default: "
                "on the Cornell box at Feps 0.004, twice as soon as every link at 0.01, and every face within 0.9%)"),
               ("all", "Every Link", "Every link into a receiver, as in the seed paper")])
    samples: IntProperty(
        name="Samples", description="Kernel sample pairs per link; more resolve shadows more exactly",
        default=16, min=1, max=1024)
    target: EnumProperty(
        name="Target", description="What the bake produces", default="VERTEX_COLORS",
        items=[("VERTEX_COLORS", "Vertex Colors", "A color attribute 'Penumbra'"),
               ("LIGHTMAPS", "Lightmaps", "An image '<object>_penumbra' over a lightmap UV map"),
               ("BOTH", "Both", "Vertex colors and lightmaps")])
    vertex_color_destination: EnumProperty(
        name="Vertex Colors On", default="ORIGINAL",
        items=[("ORIGINAL", "Original Mesh", "Sampled onto each baked mesh's face corners"),
               ("ADAPTIVE", "New Object",
                "A new object '<object>_penumbra' holding Penumbra's adaptive mesh")])
    size_mode: EnumProperty(name="Lightmap Size", items=SIZE_MODES, default="RESOLUTION")
    resolution: IntProperty(name="Resolution", description="Texels on each side of a lightmap",
                            default=256, min=16, max=16384)
    texel_density: FloatProperty(name="Texel Density", description="Lightmap texels per unit of length",
                                 default=32.0, min=0.001, max=1e6)
    uv_source: EnumProperty(
        name="UVs", default="LIGHTMAP_PACK",
        items=[("EXISTING", "Existing Map", "Bake over a UV map the meshes have"),
               ("LIGHTMAP_PACK", "Lightmap Pack", "Generate a 'Lightmap' map with Lightmap Pack"),
               ("SMART_PROJECT", "Smart UV Project", "Generate a 'Lightmap' map with Smart UV Project")])
    uv_map: StringProperty(name="UV Map",
                           description="The map to bake over; empty: each mesh's active render map")
    scope: EnumProperty(
        name="Scope", default="VISIBLE",
        description="Objects that receive results; every visible object takes part in the lighting",
        items=[("SELECTED", "Selected", "Selected visible meshes"),
               ("VISIBLE", "All Visible", "Every visible mesh")])
    image_storage: EnumProperty(
        name="Images", default="SAVE",
        items=[("SAVE", "Save Beside .blend",
                "EXR files in a folder beside the .blend (packed while it is unsaved)"),
               ("PACK", "Pack", "Packed into the .blend")])
    threads: IntProperty(name="Threads", description="Worker threads (0: all cores)",
                         default=0, min=0, max=1024)
    bake_directory: StringProperty(name="Last Bake", subtype="DIR_PATH",
                                   description="Penumbra's output of the last bake, for Export to POV-Ray")
    pov_directory: StringProperty(name="POV-Ray Folder", subtype="DIR_PATH", default="//povray/")
    pov_render: BoolProperty(name="Render", description="Render scene.pov with POV-Ray after exporting",
                             default=True)


class PenumbraObjectSettings(bpy.types.PropertyGroup):
    override_size: BoolProperty(name="Own Lightmap Size",
                                description="Use this object's lightmap size instead of the scene's")
    size_mode: EnumProperty(name="Lightmap Size", items=SIZE_MODES, default="RESOLUTION")
    resolution: IntProperty(name="Resolution", default=256, min=16, max=16384)
    texel_density: FloatProperty(name="Texel Density", default=32.0, min=0.001, max=1e6)


class PenumbraSlotRecord(bpy.types.PropertyGroup):
    link: StringProperty()                                # the slot's link before the bake
    material: PointerProperty(type=bpy.types.Material)    # its object-level material before the bake


class PenumbraObjectResult(bpy.types.PropertyGroup):
    baked: BoolProperty()
    mean_radiosity: FloatVectorProperty(name="Mean Radiosity", size=3)
    display_material: PointerProperty(type=bpy.types.Material)
    image: PointerProperty(type=bpy.types.Image)
    adaptive_object: PointerProperty(type=bpy.types.Object)
    has_attribute: BoolProperty()
    uv_map: StringProperty()            # the UV map the lightmap is shown over
    generated_uv_map: StringProperty()  # a UV map the bake created (Clear removes it)
    added_slot: BoolProperty()          # a material slot the bake added to a mesh without one
    slots: CollectionProperty(type=PenumbraSlotRecord)
    was_hidden: BoolProperty()          # the object's visibility before an adaptive object replaced it
    was_hidden_render: BoolProperty()


classes = (PenumbraSceneSettings, PenumbraObjectSettings, PenumbraSlotRecord, PenumbraObjectResult)


def register_properties():
    bpy.types.Scene.penumbra = PointerProperty(type=PenumbraSceneSettings)
    bpy.types.Object.penumbra = PointerProperty(type=PenumbraObjectSettings)
    bpy.types.Object.penumbra_result = PointerProperty(type=PenumbraObjectResult)


def unregister_properties():
    del bpy.types.Object.penumbra_result
    del bpy.types.Object.penumbra
    del bpy.types.Scene.penumbra
