"""The Penumbra panels: Render Properties (the bake) and Object Properties (lightmap size, results)."""

import bpy

from .operators import RunningBake


class RENDER_PT_penumbra(bpy.types.Panel):
    bl_label = "Penumbra"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "render"

    def draw(self, context):
        settings = context.scene.penumbra
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        column = layout.column()
        column.prop(settings, "oracle")
        column.prop(settings, "eps")
        weighted = column.column()
        weighted.active = settings.oracle in ("cebw", "tebw")
        weighted.prop(settings, "T")
        weighted.prop(settings, "weighted_links")
        column.prop(settings, "samples")
        column.separator()
        column.prop(settings, "target")
        if settings.target != "LIGHTMAPS":
            column.prop(settings, "vertex_color_destination")
        if settings.target != "VERTEX_COLORS":
            column.prop(settings, "size_mode")
            column.prop(settings, "resolution" if settings.size_mode == "RESOLUTION" else "texel_density")
            column.prop(settings, "uv_source")
            if settings.uv_source == "EXISTING":
                column.prop(settings, "uv_map")
            column.prop(settings, "image_storage")
        column.prop(settings, "scope")
        column.prop(settings, "threads")
        session = RunningBake.session
        if session is None:
            row = layout.row(align=True)
            row.scale_y = 1.4
            row.operator("penumbra.bake", icon="RENDER_STILL")
            row.operator("penumbra.clear", icon="X")
        else:
            box = layout.box()
            box.label(text=f"Baking: {session.progress.status()}", icon="TIME")
            box.operator("penumbra.cancel", icon="CANCEL")
        layout.separator()
        pov = layout.column(heading="POV-Ray")
        pov.prop(settings, "pov_directory")
        pov.prop(settings, "pov_render")
        pov.operator("penumbra.export_pov", icon="EXPORT")


class OBJECT_PT_penumbra(bpy.types.Panel):
    bl_label = "Penumbra"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "object"

    @classmethod
    def poll(cls, context):
        return context.object is not None and context.object.type == "MESH"

    def draw(self, context):
        obj = context.object
        own, result = obj.penumbra, obj.penumbra_result
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        layout.prop(own, "override_size")
        column = layout.column()
        column.active = own.override_size
        column.prop(own, "size_mode")
        column.prop(own, "resolution" if own.size_mode == "RESOLUTION" else "texel_density")
        if result.baked:
            r, g, b = result.mean_radiosity
            layout.label(text=f"Mean radiosity {r:.4g}, {g:.4g}, {b:.4g}")
            if result.image is not None:
                layout.label(text=f"Lightmap {result.image.name} over UV map {result.uv_map}",
                             icon="IMAGE_DATA")
            if result.has_attribute:
                layout.label(text="Color attribute Penumbra", icon="GROUP_VCOL")
            if result.adaptive_object is not None:
                layout.label(text=f"Adaptive mesh {result.adaptive_object.name}", icon="MESH_DATA")


classes = (RENDER_PT_penumbra, OBJECT_PT_penumbra)
