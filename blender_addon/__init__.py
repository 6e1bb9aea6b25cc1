"""Penumbra for Blender: bakes diffuse light with the penumbra command line (hierarchical radiosity)
into color attributes and lightmaps, and exports the result to POV-Ray.

The core package (scene export, running penumbra, reading its results) imports no bpy; the blender
package holds the properties, operators and panels."""

bl_info = {
    "name": "Penumbra",
    "author": "Penumbra developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Properties > Render > Penumbra",
    "description": "Bake diffuse light with Penumbra's hierarchical radiosity",
    "category": "Render",
}

import bpy  # noqa: E402

from .blender import operators, panels, preferences, properties  # noqa: E402

classes = properties.classes + preferences.classes + operators.classes + panels.classes


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    properties.register_properties()


def unregister():
    properties.unregister_properties()
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
