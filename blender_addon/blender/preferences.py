"""Add-on preferences: where the penumbra and povray executables are."""

import os

import bpy

ADDON_PACKAGE = __package__.rpartition(".")[0]


def addon_directory():
    return os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def preferences(context):
    return context.preferences.addons[ADDON_PACKAGE].preferences


class PenumbraPreferences(bpy.types.AddonPreferences):
    bl_idname = ADDON_PACKAGE

    penumbra_executable: bpy.props.StringProperty(
        name="Penumbra Executable", subtype="FILE_PATH",
        description="The penumbra command line; empty: 'penumbra' on PATH, else the one beside the add-on")
    povray_executable: bpy.props.StringProperty(
        name="POV-Ray Executable", subtype="FILE_PATH",
        description="POV-Ray 3.7 for rendering exported scenes; empty: 'povray' on PATH")

    def draw(self, context):
        self.layout.prop(self, "penumbra_executable")
        self.layout.prop(self, "povray_executable")


classes = (PenumbraPreferences,)
