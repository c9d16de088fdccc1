#!/usr/bin/env python3
"""Render a finished text2scene run's scene.glb with Blender's Cycles from the run's scene poses.

usage: tools/blender-render.py RUN_DIR [--samples N] [--size PX] [--poses LIST] [--check]

RUN_DIR is a stylize output folder (scene.glb, renders/scene_poses.json). Writes
RUN_DIR/renders/blender_<pose>.png, one per scene pose (--poses 0,2: only those), at the poses'
size (or --size), with N Cycles samples (default 64; denoised where Blender has OpenImageDenoise).
Run as a plain command it starts `blender -b` (BLENDER names another binary) with this script;
Blender runs it with `blender -b --python tools/blender-render.py -- RUN_DIR ...`.

--check imports scene.glb only and prints one JSON line: the meshes, materials, images, meshes
without UVs and the materials whose normal map reaches the Principled BSDF (what the optional
test tests/test_e2e_blender.c reads); nothing is rendered.

Lighting: the glb has none; a warm area light just under the ceiling, a point key light in one
upper corner and a dim grey world light the room, so the renders show what the materials do
under light, not a particular room's lamps.

Debian's Blender 3.4 glTF importer uses numpy's np.bool, which numpy 1.24 removed: the shim below
puts it back before the importer loads."""
import json
import math
import os
import subprocess
import sys


def parse(argv):
    import argparse
    ap = argparse.ArgumentParser(prog="tools/blender-render.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir")
    ap.add_argument("--samples", type=int, default=64)
    ap.add_argument("--size", type=int, default=0)
    ap.add_argument("--poses", default="")
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args(argv)
    if a.samples < 1:
        ap.error("--samples must be at least 1")
    return a


def outside_blender():
    args = parse(sys.argv[1:])  # usage errors before Blender starts
    glb = os.path.join(args.run_dir, "scene.glb")
    if not os.path.isfile(glb):
        sys.exit(f"{glb}: no such file (RUN_DIR must be a finished stylize output folder)")
    blender = os.environ.get("BLENDER", "blender")
    cmd = [blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python", os.path.abspath(__file__), "--"]
    # Blender's embedded Python takes its standard library from the python3 first on PATH: one from
    # pyenv or a virtualenv (this script's own interpreter) hides the system's numpy from it
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONHOME", "PYTHONPATH", "VIRTUAL_ENV")
           and not k.startswith("PYENV")}
    mine = {os.path.realpath(p) for p in (sys.prefix, sys.base_prefix) if os.path.realpath(p) != "/usr"}
    env["PATH"] = os.pathsep.join(d for d in os.environ.get("PATH", "").split(os.pathsep)
                                  if ".pyenv" not in d and not any(os.path.realpath(d).startswith(m) for m in mine))
    try:
        r = subprocess.run(cmd + sys.argv[1:], env=env)
    except FileNotFoundError:
        sys.exit(f"{blender}: not found (apt-get install blender, or set BLENDER)")
    sys.exit(r.returncode)


def import_glb(path):
    try:
        import numpy as np
    except ImportError:
        sys.exit("Blender's Python has no numpy, which its glTF importer needs: apt-get install python3-numpy")
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)  # numpy 1.24 warns on the very lookup
        missing = not hasattr(np, "bool")
    if missing:
        np.bool = bool  # Blender 3.4's io_import_scene_gltf2 with numpy >= 1.24
    import bpy
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=path)
    return bpy


def normal_map_connected(mat):
    """The material's Normal Map node feeds the Principled BSDF's Normal input."""
    if not mat.use_nodes:
        return False
    for node in mat.node_tree.nodes:
        if node.type == "BSDF_PRINCIPLED":
            for link in node.inputs["Normal"].links:
                src = link.from_node
                if src.type == "NORMAL_MAP" and src.inputs["Color"].links:
                    return True
    return False


def roughness_textured(mat):
    if not mat.use_nodes:
        return False
    for node in mat.node_tree.nodes:
        if node.type == "BSDF_PRINCIPLED" and node.inputs["Roughness"].links:
            return True
    return False


def check(bpy):
    meshes = [o for o in bpy.data.objects if o.type == "MESH"]
    report = {
        "meshes": len(meshes),
        "materials": len(bpy.data.materials),
        "images": len(bpy.data.images),
        "without_uv": sorted(o.name for o in meshes if not o.data.uv_layers),
        "normal_mapped": sorted(m.name for m in bpy.data.materials if normal_map_connected(m)),
        "roughness_mapped": sorted(m.name for m in bpy.data.materials if roughness_textured(m)),
        "structure": sorted(o.name for o in meshes if "t2s_structure" in o.keys() or
                            (o.parent is not None and "t2s_structure" in o.parent.keys())),
    }
    print("T2S-BLENDER " + json.dumps(report))


def pose_camera(bpy, pose, size):
    """A Blender camera at a pose of scene_poses.json (view: world -> camera, column-major, y up)."""
    from mathutils import Matrix
    v, p = pose["view"], pose["mvp"]
    view = Matrix([[v[c * 4 + r] for c in range(4)] for r in range(4)])
    mvp = Matrix([[p[c * 4 + r] for c in range(4)] for r in range(4)])
    proj = mvp @ view.inverted()
    fov = 2.0 * math.atan(1.0 / proj[1][1])
    aspect = proj[1][1] / proj[0][0]
    # the glTF importer turns y-up into Blender's z-up: (x, y, z) -> (x, -z, y)
    yup_to_zup = Matrix(((1, 0, 0, 0), (0, 0, -1, 0), (0, 1, 0, 0), (0, 0, 0, 1)))
    cam_data = bpy.data.cameras.new("t2s_pose")
    cam_data.sensor_fit = "VERTICAL"
    cam_data.angle_y = fov
    cam_data.clip_start, cam_data.clip_end = 0.01, 200.0
    cam = bpy.data.objects.new("t2s_pose", cam_data)
    bpy.context.scene.collection.objects.link(cam)
    cam.matrix_world = yup_to_zup @ view.inverted()
    r = bpy.context.scene.render
    r.resolution_x, r.resolution_y = int(round(size * aspect)), size
    return cam


def light_room(bpy):
    from mathutils import Vector
    scene = bpy.context.scene
    lo = Vector((math.inf,) * 3)
    hi = Vector((-math.inf,) * 3)
    for o in scene.objects:
        if o.type != "MESH":
            continue
        for c in o.bound_box:
            w = o.matrix_world @ Vector(c)
            lo = Vector(map(min, lo, w))
            hi = Vector(map(max, hi, w))
    centre, extent = (lo + hi) / 2, hi - lo
    world = bpy.data.worlds.new("t2s_world")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.6, 0.62, 0.65, 1)
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.35
    scene.world = world
    # a warm ceiling panel, most of the room's light, and a weaker sun-like key from one side
    area = bpy.data.lights.new("t2s_ceiling", "AREA")
    area.shape = "RECTANGLE"
    area.size, area.size_y = extent.x * 0.6, extent.y * 0.6
    area.energy = 10.0 * max(extent.x * extent.y, 1.0)
    area.color = (1.0, 0.93, 0.85)
    a = bpy.data.objects.new("t2s_ceiling", area)
    a.location = (centre.x, centre.y, hi.z - 0.05 * extent.z)
    scene.collection.objects.link(a)
    point = bpy.data.lights.new("t2s_key", "POINT")
    point.energy = 15.0 * max(extent.x, extent.y)
    point.shadow_soft_size = 0.3
    k = bpy.data.objects.new("t2s_key", point)
    k.location = (lo.x + 0.25 * extent.x, lo.y + 0.3 * extent.y, lo.z + 0.75 * extent.z)
    scene.collection.objects.link(k)


def render(bpy, args):
    scene = bpy.context.scene
    poses_path = os.path.join(args.run_dir, "renders", "scene_poses.json")
    try:
        with open(poses_path) as f:
            poses = json.load(f)
    except OSError as e:
        sys.exit(f"{poses_path}: {e.strerror} (a run from before scene poses were written: run "
                 "`text2scene stylize ... --resume` on it to redo the output stage)")
    size = args.size or int(poses.get("size", 512))
    pick = [int(x) for x in args.poses.split(",") if x.strip()] if args.poses else range(len(poses["poses"]))
    scene.render.engine = "CYCLES"
    scene.cycles.samples = args.samples
    scene.cycles.device = "CPU"
    try:
        scene.cycles.use_denoising = True
        scene.cycles.denoiser = "OPENIMAGEDENOISE"
    except (AttributeError, TypeError):
        scene.cycles.use_denoising = False
    scene.render.image_settings.file_format = "PNG"
    scene.view_settings.view_transform = "Filmic"
    light_room(bpy)
    for i in pick:
        if not 0 <= i < len(poses["poses"]):
            sys.exit(f"--poses: pose {i} of {len(poses['poses'])}")
        cam = pose_camera(bpy, poses["poses"][i], size)
        scene.camera = cam
        out = os.path.join(os.path.abspath(args.run_dir), "renders", f"blender_{i:02d}.png")
        scene.render.filepath = out
        bpy.ops.render.render(write_still=True)
        print(f"T2S-BLENDER wrote {out}")


def inside_blender():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    args = parse(argv)
    bpy = import_glb(os.path.abspath(os.path.join(args.run_dir, "scene.glb")))
    if args.check:
        check(bpy)
    else:
        render(bpy, args)


if __name__ == "__main__":
    try:
        import bpy  # noqa: F401  (only inside Blender)
    except ImportError:
        outside_blender()
    else:
        inside_blender()
