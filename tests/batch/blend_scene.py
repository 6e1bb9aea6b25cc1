"""A .blend made by Blender from an example OBJ (its importer reads Kd and Ke), for batch tests."""
import os
import shutil
import subprocess


def blend_from_example(examples, scene, folder):
    """Copies examples/SCENE into FOLDER and saves FOLDER/SCENE.blend from its OBJ; returns its path."""
    shutil.copytree(os.path.join(examples, scene), folder)
    blend = os.path.join(folder, scene + ".blend")
    make = subprocess.run(["blender", "-b", "--factory-startup", "-noaudio", "--python-expr",
                           "import bpy; bpy.ops.wm.read_factory_settings(use_empty=True); "
                           f"bpy.ops.wm.obj_import(filepath={os.path.join(folder, scene + '.obj')!r}); "
                           f"bpy.ops.wm.save_as_mainfile(filepath={blend!r})"],
                          capture_output=True, text=True, timeout=120)
    if make.returncode != 0 or not os.path.isfile(blend):
        raise RuntimeError(f"Blender could not make {blend}: {make.stdout[-500:]}{make.stderr[-500:]}")
    return blend
