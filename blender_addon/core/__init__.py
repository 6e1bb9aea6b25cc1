"""Penumbra add-on core: scene export, the penumbra process and its results; no bpy."""
