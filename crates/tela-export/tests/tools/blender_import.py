"""Imports a tela .glb (or .usda, where Blender has USD) in Blender and prints
its objects, shape keys and a vertex at frames 1, 21, 61 (by hand, not in CI):
    blender --background --factory-startup --python blender_import.py -- FILE
"""
import bpy, sys
import numpy
numpy.bool = bool  # Blender 3.4.1 glTF importer uses an alias numpy 1.24 removed
path = sys.argv[sys.argv.index("--") + 1]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.context.scene.render.fps = 1000  # the run's frame rate: 1/(substeps dt)
if path.endswith(".usda"):
    bpy.ops.wm.usd_import(filepath=path)
else:
    bpy.ops.import_scene.gltf(filepath=path)
sc = bpy.context.scene
print("IMPORTED", path, "frames", sc.frame_start, sc.frame_end, "fps", sc.render.fps)
for o in bpy.data.objects:
    d = o.data
    info = ""
    if o.type == "MESH":
        info = f"verts {len(d.vertices)} faces {len(d.polygons)}"
        if d.shape_keys: info += f" shape_keys {len(d.shape_keys.key_blocks)}"
        mods = [m.type for m in o.modifiers]
        if mods: info += f" modifiers {mods}"
    anim = o.animation_data.action.name if o.animation_data and o.animation_data.action else "-"
    print("OBJ", o.name, o.type, info, "action", anim)
# evaluate cloth vertex at two frames
cloth = max((o for o in bpy.data.objects if o.type == "MESH"), key=lambda o: len(o.data.vertices))
for f in (10, 40):
    sc.frame_set(f)
    dg = bpy.context.evaluated_depsgraph_get()
    ev = cloth.evaluated_get(dg)
    v = ev.data.vertices[0].co
    print("FRAME", f, "vertex0", tuple(round(c, 5) for c in v))
sk = cloth.data.shape_keys
print("SHAPEKEY_ACTION", sk.animation_data.action.name if sk and sk.animation_data and sk.animation_data.action else "-",
      "fcurves", len(sk.animation_data.action.fcurves) if sk and sk.animation_data and sk.animation_data.action else 0)
mid = len(cloth.data.vertices) // 2 + 20
for f in (1, 21, 61):
    sc.frame_set(f)
    ev = cloth.evaluated_get(bpy.context.evaluated_depsgraph_get())
    print("FRAME", f, "vertex", mid, tuple(round(c, 5) for c in ev.data.vertices[mid].co))
