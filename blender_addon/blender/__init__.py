"""Penumbra's Blender layer: properties, preferences, operators and panels (everything that uses bpy)."""
