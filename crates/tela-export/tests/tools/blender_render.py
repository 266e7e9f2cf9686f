"""Renders frame FRAME of a tela .glb in Blender (by hand, not in CI):
    blender --background --factory-startup --python blender_render.py -- FILE.glb FRAME OUT.png
FILE.glb from e.g. `tela run drape-table --substeps 10 --frames 600 --export gltf FILE.glb --every 20`;
Blender frame = run frame + 1 with the scene at the run's 1000 frames/s (1/(substeps dt)).
"""
import bpy, sys, math
import numpy
numpy.bool = bool  # Blender 3.4.1's glTF importer uses an alias numpy 1.24 removed
path, frame, out = sys.argv[sys.argv.index("--") + 1:]
bpy.ops.wm.read_factory_settings(use_empty=True)
sc = bpy.context.scene
sc.render.fps = 1000  # the run's frame rate, 1/(substeps dt)
bpy.ops.import_scene.gltf(filepath=path)
cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
sc.collection.objects.link(cam)
cam.location = (2.2, -2.6, 1.9)
import mathutils
target = mathutils.Vector((0.0, 0.0, 0.55))
cam.rotation_euler = (target - cam.location).to_track_quat('-Z', 'Y').to_euler()
sc.camera = cam
sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
sun.rotation_euler = (math.radians(40), math.radians(20), math.radians(30))
sc.collection.objects.link(sun)
world = bpy.data.worlds.new("w"); world.color = (0.6, 0.65, 0.7); sc.world = world
sc.render.engine = "CYCLES"
sc.cycles.samples = 8
sc.cycles.use_denoising = False
for l in sc.view_layers: l.cycles.use_denoising = False
sc.render.resolution_x, sc.render.resolution_y = 480, 320
sc.frame_set(int(frame))
sc.render.filepath = out
bpy.ops.render.render(write_still=True)
print("RENDERED", out)
