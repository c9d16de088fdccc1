#!/usr/bin/env python3
"""Writes a scene folder of N copies of the demo bedroom's objects in a room grown to hold them.

usage: tools/make_grid_scene.py N OUT_DIR [--demo DIR]   (DIR: assets/demo, what make_demo_scene writes)

The scenes that `stylize --plan`'s cost model is fitted and checked on (docs/plan.md): object k is
the demo's object k mod 10 (its mesh, class, text and rotation), copy k // 10 of it, each standing
in its own cell of a grid centred in the room. A cell is as wide as the largest footprint of any
demo object after its rotation plus a margin, so no two objects overlap; the demo's room is
scaled uniformly by max(2, what the grid needs), so 5–40 objects stand in a room at least 2× the
demo's. Objects keep the demo's height above the floor (the lamp and the painting float where
the demo's nightstand and wall held them). The meshes are copied into OUT_DIR, which is then a
scene folder like assets/demo: OUT_DIR/scene.json is what `text2scene stylize` reads."""
import json
import math
import pathlib
import shutil
import sys

ROOM_W, ROOM_D = 4.0, 4.5  # the demo room's floor (make_demo_scene.c ROOM_W, ROOM_D), centred on the origin
MARGIN = 0.3               # metres between two cells' footprints


def footprint(mesh_path, rot_deg_y, quat):
    """Half-extents in x and z of the mesh after the object's rotation about y."""
    if quat is not None:
        x, y, z, w = quat
        angle = 2 * math.atan2(y, w)  # the demo's quaternions turn about y only
    else:
        angle = math.radians(rot_deg_y)
    c, s = math.cos(angle), math.sin(angle)
    lo, hi = [math.inf, math.inf], [-math.inf, -math.inf]
    with open(mesh_path) as f:
        for line in f:
            if not line.startswith("v "):
                continue
            px, _, pz = (float(t) for t in line.split()[1:4])
            rx, rz = c * px + s * pz, -s * px + c * pz
            lo = [min(lo[0], rx), min(lo[1], rz)]
            hi = [max(hi[0], rx), max(hi[1], rz)]
    if lo[0] == math.inf:
        sys.exit(f"make_grid_scene: {mesh_path}: no vertices")
    return max(abs(lo[0]), abs(hi[0])), max(abs(lo[1]), abs(hi[1]))


def main(argv):
    args = [a for a in argv if not a.startswith("--")]
    demo = pathlib.Path(__file__).resolve().parent.parent / "assets" / "demo"
    if "--demo" in argv:
        i = argv.index("--demo")
        if i + 1 >= len(argv):
            sys.exit("usage: make_grid_scene.py N OUT_DIR [--demo DIR]")
        demo = pathlib.Path(argv[i + 1])
        args = [a for a in args if a != argv[i + 1]]
    if len(args) != 2 or not args[0].isdigit() or int(args[0]) < 1:
        print("usage: make_grid_scene.py N OUT_DIR [--demo DIR]  (N >= 1 objects)", file=sys.stderr)
        return 2
    n, out = int(args[0]), pathlib.Path(args[1])
    manifest_path = demo / "scene.json"
    try:
        demo_scene = json.loads(manifest_path.read_text())
    except (OSError, ValueError) as e:
        sys.exit(f"make_grid_scene: {manifest_path}: {e}")
    objects = demo_scene["objects"]
    half = 0.0
    for o in objects:
        t = o.get("transform", {})
        rot = t.get("rotation_deg", [0, 0, 0])[1]
        hx, hz = footprint(demo / o["mesh"], rot, t.get("rotation_quat"))
        half = max(half, hx, hz)
    cell = 2 * half + MARGIN
    cols = math.ceil(math.sqrt(n))
    rows = math.ceil(n / cols)
    scale = max(2.0, (cols * cell + MARGIN) / ROOM_W, (rows * cell + MARGIN) / ROOM_D)

    out.mkdir(parents=True, exist_ok=True)
    meshes = {s["mesh"] for s in demo_scene["structure"]} | {o["mesh"] for o in objects}
    for m in sorted(meshes):
        shutil.copyfile(demo / m, out / m)
    structure = []
    for s in demo_scene["structure"]:
        e = dict(s)
        e["transform"] = {"scale": round(scale, 4)}
        structure.append(e)
    placed = []
    for k in range(n):
        src = objects[k % len(objects)]
        t = dict(src.get("transform", {}))
        r, c = divmod(k, cols)
        x = (c - (cols - 1) / 2) * cell
        z = (r - (rows - 1) / 2) * cell
        y = t.get("translation", [0, 0, 0])[1]
        t["translation"] = [round(x, 4), y, round(z, 4)]
        o = dict(src)
        o["id"] = f"{src['id']}_{k // len(objects)}"
        o["transform"] = t
        placed.append(o)
    scene = {"name": f"grid-{n}", "scene_text": demo_scene.get("scene_text", "a room"), "up": demo_scene.get("up", "+y"),
             "structure": structure, "objects": placed}
    (out / "scene.json").write_text(json.dumps(scene, indent=1) + "\n")
    if (demo / "target.png").exists():
        shutil.copyfile(demo / "target.png", out / "target.png")
    print(f"{out / 'scene.json'}: {n} objects in a {cols}x{rows} grid of {cell:.2f} m cells, room scaled {scale:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
