# Renders one exported frame of swirl with Blender's Cycles on the CPU (docs/gallery.md):
#   blender -b --python scripts/render_blender.py -- --frame out/SCENE/fluid.0031.vdb \
#       [--bodies out/SCENE/propeller.0031.obj ...] --camera-from assets/scenes/SCENE.json --out picture.png \
#       [--width 480 --height 270 --samples 16] [--motion-blur]
#   blender -b --python scripts/render_blender.py -- --check FILE.vdb [--grids surface vel density]
# The frame's `surface` level set becomes a mesh through a Volume to Mesh modifier (threshold 0: the zero
# crossing), shaded as water; the bodies are the OBJ meshes of `outputs.bodies` with "meshes": true, already
# placed in world space. Everything stays in swirl's world frame (metres, y up as the scenes have it): the OBJ
# files are imported without Blender's axis conversion and the camera is built from the scene's
# `outputs.preview.camera` (position, look_at, up, vertical fov), as app/render/preview.cpp does, so the picture
# frames what the preview frames. Denoising is off: Debian's Cycles is built without OpenImageDenoise.
# --check loads every grid of the file, converts `surface` to a mesh and fails (exit 1) unless every edge of that
# mesh has exactly two faces (a closed surface); the `blender`-labelled ctest runs it.
import argparse
import json
import math
import os
import sys

import bmesh
import bpy
from mathutils import Matrix, Vector


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="render_blender.py")
    p.add_argument("--frame", help="fluid.NNNN.vdb with a `surface` level set (and `vel` for --motion-blur)")
    p.add_argument("--bodies", nargs="*", default=[], help="body meshes NAME.NNNN.obj, world space")
    p.add_argument("--camera-from", help="scene JSON whose outputs.preview.camera places the camera")
    p.add_argument("--out", help="PNG to write")
    p.add_argument("--width", type=int, default=480)
    p.add_argument("--height", type=int, default=270)
    p.add_argument("--samples", type=int, default=16, help="Cycles samples per pixel (no denoiser)")
    p.add_argument("--motion-blur", action="store_true",
                   help="blur with the frame's `vel` grid (the volume's velocity grid, one frame of 1/30 s)")
    p.add_argument("--check", metavar="VDB", help="load every grid, mesh `surface`, require a closed mesh")
    p.add_argument("--grids", nargs="*", default=["surface"], help="with --check: grids the file must hold")
    return p.parse_args(argv)


def empty_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    return bpy.context.scene


def load_volume(path, scene):
    """The frame as a Volume object; every grid loaded (raises if Blender cannot read one)."""
    volume = bpy.data.volumes.new(os.path.basename(path))
    volume.filepath = os.path.abspath(path)
    volume.grids.load()
    if not volume.grids.is_loaded:
        raise RuntimeError(f"{path}: Blender could not load the grids ({volume.grids.error_message})")
    obj = bpy.data.objects.new("fluid_volume", volume)
    scene.collection.objects.link(obj)
    return obj


def surface_mesh(volume_obj, scene):
    """A mesh object meshing the volume's `surface` grid at its zero crossing (Volume to Mesh modifier)."""
    mesh_obj = bpy.data.objects.new("fluid_surface", bpy.data.meshes.new("fluid_surface"))
    scene.collection.objects.link(mesh_obj)
    mod = mesh_obj.modifiers.new("volume_to_mesh", "VOLUME_TO_MESH")
    mod.object = volume_obj
    mod.grid_name = "surface"
    mod.resolution_mode = "GRID"  # the exported voxels, no resampling
    mod.threshold = 0.0           # φ = 0; Blender meshes a level-set grid's interior (φ < 0) as inside
    mod.adaptivity = 0.0
    mod.use_smooth_shade = True
    volume_obj.hide_render = True  # the mesh is what renders; the volume only feeds it
    volume_obj.hide_viewport = True
    return mesh_obj


def evaluated_bmesh(obj):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    bm = bmesh.new()
    bm.from_mesh(evaluated.to_mesh())
    evaluated.to_mesh_clear()
    return bm


def check(path, expected):
    scene = empty_scene()
    volume_obj = load_volume(path, scene)
    names = [g.name for g in volume_obj.data.grids]
    for g in volume_obj.data.grids:
        if not g.load():
            raise RuntimeError(f"{path}: grid {g.name} did not load")
    print(f"check: {path}: grids {', '.join(names)}")
    missing = [n for n in expected + ["surface"] if n not in names]
    if missing:
        print(f"check: missing grids {', '.join(missing)}", file=sys.stderr)
        return 1
    bm = evaluated_bmesh(surface_mesh(volume_obj, scene))
    open_edges = sum(1 for e in bm.edges if len(e.link_faces) != 2)
    print(f"check: surface mesh {len(bm.verts)} vertices, {len(bm.faces)} faces, "
          f"{open_edges} edges without exactly two faces")
    if bm.verts:
        lo = [min(v.co[a] for v in bm.verts) for a in range(3)]
        hi = [max(v.co[a] for v in bm.verts) for a in range(3)]
        # Signed volume by the divergence theorem: > 0 when the faces point outwards.
        bmesh.ops.triangulate(bm, faces=bm.faces[:])
        vol = sum(f.verts[0].co.dot(f.verts[1].co.cross(f.verts[2].co)) for f in bm.faces) / 6
        print(f"check: bounds {[round(x, 4) for x in lo]} to {[round(x, 4) for x in hi]} m, "
              f"enclosed volume {vol:.6g} m³ (positive: outward normals)")
    if not bm.faces or open_edges:
        return 1
    print("check: closed")
    return 0


def material(name, color, transmission, roughness, ior=1.45):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    bsdf = m.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    bsdf.inputs["Roughness"].default_value = roughness
    bsdf.inputs["Transmission"].default_value = transmission
    bsdf.inputs["IOR"].default_value = ior
    return m


def water():
    # Clear water, slightly blue, IOR 1.33; a little roughness hides the noise of few samples.
    return material("water", (0.62, 0.80, 0.95), transmission=1.0, roughness=0.05, ior=1.33)


def import_obj(path):
    before = set(bpy.data.objects)
    # No axis conversion: the files are in swirl's world frame, as the volume is.
    if hasattr(bpy.ops.wm, "obj_import"):
        bpy.ops.wm.obj_import(filepath=os.path.abspath(path), forward_axis="Y", up_axis="Z")
    else:
        bpy.ops.import_scene.obj(filepath=os.path.abspath(path), axis_forward="Y", axis_up="Z")
    return [o for o in bpy.data.objects if o not in before]


def place_camera(scene, scene_json):
    """The scene's preview camera: eye, look_at, up and vertical field of view (preview.cpp's pinhole)."""
    with open(scene_json) as f:
        cam_json = json.load(f)["outputs"]["preview"]["camera"]
    eye, target = Vector(cam_json["position"]), Vector(cam_json["look_at"])
    up = Vector(cam_json.get("up", [0, 1, 0]))
    forward = (target - eye).normalized()
    right = forward.cross(up).normalized()
    true_up = right.cross(forward)
    # Blender's camera looks down its local −Z with +Y up.
    rot = Matrix((right, true_up, -forward)).transposed()
    cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    cam.matrix_world = Matrix.Translation(eye) @ rot.to_4x4()
    cam.data.sensor_fit = "VERTICAL"
    cam.data.angle_y = math.radians(cam_json.get("fov", 45.0))
    cam.data.clip_end = 1000
    scene.collection.objects.link(cam)
    scene.camera = cam
    return up


def tank_floor(scene, scene_json, up):
    """A grey floor under the fluid: the lowest face of the scene's first inside box, else the volume's bottom."""
    with open(scene_json) as f:
        boundaries = json.load(f).get("boundaries", [])
    box = next((b for b in boundaries if b.get("shape") == "box" and b.get("inside")), None)
    if box is None:
        return
    lo, hi = Vector(box["min"]), Vector(box["max"])
    axis = max(range(3), key=lambda a: abs(up[a]))
    centre = (lo + hi) / 2
    centre[axis] = lo[axis]
    size = max(hi[a] - lo[a] for a in range(3) if a != axis)
    bpy.ops.mesh.primitive_plane_add(size=4 * size, location=centre)
    plane = bpy.context.active_object
    if axis == 1:
        plane.rotation_euler = (math.radians(-90), 0, 0)
    elif axis == 0:
        plane.rotation_euler = (0, math.radians(90), 0)
    plane.data.materials.append(material("floor", (0.55, 0.55, 0.52), transmission=0.0, roughness=0.6))


def lights(scene, up):
    world = bpy.data.worlds.new("sky")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.55, 0.62, 0.72, 1)
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.8
    scene.world = world
    sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
    sun.data.energy = 3.0
    # From above and to the side of the up axis, so the water's faces read.
    sun.rotation_mode = "QUATERNION"
    sun.rotation_quaternion = Vector((0.4, 1.0, 0.3)).normalized().to_track_quat("Z", "Y") if up[1] else \
        Vector((0.4, 0.3, 1.0)).normalized().to_track_quat("Z", "Y")
    scene.collection.objects.link(sun)


def cycles_cpu(scene, args):
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = args.samples
    scene.cycles.use_denoising = False  # Debian's Cycles has no OpenImageDenoise
    scene.cycles.max_bounces = 8
    scene.cycles.transmission_bounces = 8
    scene.render.resolution_x, scene.render.resolution_y = args.width, args.height
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.filepath = os.path.abspath(args.out)


def render(args):
    scene = empty_scene()
    volume_obj = load_volume(args.frame, scene)
    fluid = surface_mesh(volume_obj, scene)
    fluid.data.materials.append(water())
    grids = [g.name for g in volume_obj.data.grids]
    if args.motion_blur and "vel" in grids:
        # Cycles blurs a volume along its velocity grid; the Volume to Mesh output carries no velocity, so
        # this shows only where the volume itself is rendered (kept for renderers that read it).
        volume_obj.data.velocity_grid = "vel"
        scene.render.use_motion_blur = True
    body = material("bodies", (0.75, 0.35, 0.12), transmission=0.0, roughness=0.4)
    for path in args.bodies:
        for obj in import_obj(path):
            obj.data.materials.clear()
            obj.data.materials.append(body)
    up = place_camera(scene, args.camera_from)
    tank_floor(scene, args.camera_from, up)
    lights(scene, up)
    cycles_cpu(scene, args)
    bpy.ops.render.render(write_still=True)
    print(f"render_blender: wrote {args.out} ({args.width}×{args.height}, {args.samples} samples; grids {grids})")
    return 0


def main():
    args = parse_args()
    if args.check:
        return check(args.check, args.grids)
    if not (args.frame and args.camera_from and args.out):
        print("render_blender.py: --frame, --camera-from and --out are needed (or --check FILE.vdb)", file=sys.stderr)
        return 2
    return render(args)


if __name__ == "__main__":
    try:
        code = main()
    except Exception as e:  # Blender keeps running after a script's exception; make the exit code say it
        print(f"render_blender.py: {e}", file=sys.stderr)
        code = 1
    sys.stdout.flush()
    os._exit(code)  # sys.exit inside Blender's Python may not end Blender with the code
