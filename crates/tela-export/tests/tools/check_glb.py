"""Checks tela's .glb export of crates/tela-export/tests/every-shape.toml with
pygltflib: the cloth mesh's vertex count, and its positions at the given
frames (the base mesh plus the frame's morph target, the one the STEP weights
animation switches on at the frame's time) against the OBJ files
`tela run --export-obj` wrote for them.

usage: check_glb.py FILE.glb OBJ_DIR FRAME [FRAME...]
"""

import sys

import numpy as np
import pygltflib

FRAME_S = 8 * 5e-4
F32_EPS = 2.0**-24
DTYPES = {5125: np.uint32, 5126: np.float32}
WIDTH = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}


def read_obj(path):
    with open(path) as f:
        return np.array([[float(x) for x in l.split()[1:4]] for l in f if l.startswith("v ")])


def view_bytes(g, blob, index, offset, count, dtype, width):
    v = g.bufferViews[index]
    itemsize = np.dtype(dtype).itemsize * width
    stride = v.byteStride or itemsize
    start = (v.byteOffset or 0) + offset
    rows = [np.frombuffer(blob, dtype, width, start + k * stride) for k in range(count)]
    return np.array(rows).reshape(count, width)


def accessor(g, blob, index):
    a = g.accessors[index]
    dtype, width = DTYPES[a.componentType], WIDTH[a.type]
    if a.bufferView is None:
        data = np.zeros((a.count, width), dtype)
    else:
        data = view_bytes(g, blob, a.bufferView, a.byteOffset or 0, a.count, dtype, width).copy()
    if a.sparse is not None:
        s = a.sparse
        idx = view_bytes(g, blob, s.indices.bufferView, s.indices.byteOffset or 0, s.count,
                         DTYPES[s.indices.componentType], 1)[:, 0]
        data[idx] = view_bytes(g, blob, s.values.bufferView, s.values.byteOffset or 0, s.count, dtype, width)
    return data


def main(path, obj_dir, frames):
    g = pygltflib.GLTF2().load(path)
    blob = g.binary_blob()
    cloth = next(m for m in g.meshes if m.name == "cloth")
    prim = cloth.primitives[0]
    base = accessor(g, blob, prim.attributes.POSITION).astype(np.float64)
    n = len(read_obj(f"{obj_dir}/frame_{frames[0]:04d}.obj"))
    if len(base) != n:
        raise SystemExit(f"{path}: the cloth mesh has {len(base)} vertices, the run {n}")
    anim = g.animations[0]
    ch = next(c for c in anim.channels if c.target.path == "weights")
    sampler = anim.samplers[ch.sampler]
    if sampler.interpolation != "STEP":
        raise SystemExit(f"weights interpolation {sampler.interpolation}")
    times = accessor(g, blob, sampler.input)[:, 0]
    targets = len(prim.targets)
    weights = accessor(g, blob, sampler.output)[:, 0].reshape(len(times), targets)
    for frame in frames:
        key = int(np.argmin(abs(times - frame * FRAME_S)))
        if abs(times[key] - frame * FRAME_S) > 1e-6:
            raise SystemExit(f"no key at frame {frame}'s time {frame * FRAME_S} s")
        on = np.flatnonzero(weights[key])
        if list(on) != [key] or weights[key, key] != 1.0:
            raise SystemExit(f"frame {frame}: weights switch on targets {list(on)}, expected [{key}]")
        disp = accessor(g, blob, prim.targets[key]["POSITION"]).astype(np.float64)
        pos, obj = base + disp, read_obj(f"{obj_dir}/frame_{frame:04d}.obj")
        # The displacement from the f32 base is rounded to f32 once (half an ulp);
        # the OBJ prints to 1e-9 m (5e-10 m off at most).
        tol = abs(disp) * F32_EPS + 1e-9
        bad = np.argwhere(abs(pos - obj) > tol)
        if len(bad):
            k = bad[0][0]
            raise SystemExit(f"frame {frame} point {k}: {pos[k]} != {obj[k]}")
    names = {nd.name for nd in g.nodes}
    if names != {"cloth", "ball", "arm", "block", "floor"}:
        raise SystemExit(f"nodes {names}")
    moving = {g.nodes[c.target.node].name for c in anim.channels if c.target.path in ("translation", "rotation")}
    if moving != {"ball", "arm"}:
        raise SystemExit(f"animated colliders {moving}, expected ball and arm")
    print(f"{path}: {n} vertices, {targets} morph targets; positions at frames {frames} match the run")


if __name__ == "__main__":
    if len(sys.argv) < 4:
        raise SystemExit(__doc__)
    main(sys.argv[1], sys.argv[2], [int(f) for f in sys.argv[3:]])
