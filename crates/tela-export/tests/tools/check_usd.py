"""Checks tela's .usda export of crates/tela-export/tests/every-shape.toml with
Pixar's USD (usd-core): the cloth's points at the given frames against the OBJ
files `tela run --export-obj` wrote for them, its topology against the OBJ's
faces, the frame rate, and the moving colliders' transforms against the scene's
keyframes.

usage: check_usd.py FILE.usda OBJ_DIR FRAME [FRAME...]
"""

import math
import sys

from pxr import Gf, Sdf, Usd, UsdGeom

# every-shape.toml: dt 5e-4 s, 8 substeps a frame.
FRAME_S = 8 * 5e-4
F32_EPS = 2.0**-24


def read_obj(path):
    verts, faces = [], []
    with open(path) as f:
        for line in f:
            t = line.split()
            if t and t[0] == "v":
                verts.append(tuple(float(x) for x in t[1:4]))
            elif t and t[0] == "f":
                faces.append(tuple(int(x.split("/")[0]) - 1 for x in t[1:4]))
    return verts, faces


def close(a, b, tol, what):
    for k in range(3):
        if abs(a[k] - b[k]) > tol:
            raise SystemExit(f"{what}: {tuple(a)} != {tuple(b)} (tolerance {tol})")


def main(path, obj_dir, frames):
    stage = Usd.Stage.Open(path)
    if stage is None:
        raise SystemExit(f"{path}: USD cannot open it")
    fps = stage.GetTimeCodesPerSecond()
    if not math.isclose(fps, 1.0 / FRAME_S, rel_tol=1e-12) or stage.GetFramesPerSecond() != fps:
        raise SystemExit(f"frame rate {fps} / {stage.GetFramesPerSecond()}, expected {1.0 / FRAME_S}")
    if stage.GetStartTimeCode() != 0:
        raise SystemExit(f"start time code {stage.GetStartTimeCode()}, expected 0")
    if UsdGeom.GetStageUpAxis(stage) != UsdGeom.Tokens.y or UsdGeom.GetStageMetersPerUnit(stage) != 1.0:
        raise SystemExit("the stage is not Y-up in metres")

    mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/tela/cloth"))
    if not mesh:
        raise SystemExit("no Mesh at /tela/cloth")
    counts = list(mesh.GetFaceVertexCountsAttr().Get())
    indices = list(mesh.GetFaceVertexIndicesAttr().Get())
    times = mesh.GetPointsAttr().GetTimeSamples()
    if stage.GetEndTimeCode() != times[-1]:
        raise SystemExit(f"end time code {stage.GetEndTimeCode()}, last sample {times[-1]}")
    for frame in frames:
        if frame not in times:
            raise SystemExit(f"frame {frame} has no points sample (samples: {times[:5]}...)")
        verts, faces = read_obj(f"{obj_dir}/frame_{frame:04d}.obj")
        pts = mesh.GetPointsAttr().Get(Usd.TimeCode(frame))
        normals = mesh.GetNormalsAttr().Get(Usd.TimeCode(frame))
        if len(pts) != len(verts) or len(normals) != len(verts):
            raise SystemExit(f"frame {frame}: {len(pts)} points, {len(normals)} normals, the run has {len(verts)}")
        # The points are the run's f64 positions rounded to f32; the OBJ's, printed to 1e-9 m.
        for k, (p, v) in enumerate(zip(pts, verts)):
            close(p, v, max(abs(x) for x in v) * F32_EPS + 1e-9, f"frame {frame} point {k}")
        for n in normals:
            if abs(Gf.Vec3d(n).GetLength() - 1.0) > 1e-6:
                raise SystemExit(f"frame {frame}: normal {n} is not unit")
        if counts != [3] * len(faces) or indices != [i for f in faces for i in f]:
            raise SystemExit(f"frame {frame}: faces differ from the run's OBJ")
    print(f"{path}: points at frames {frames} match the run; {len(times)} samples at {fps} frames/s")

    # The keyframed ball moves its centre by (0.1, 0.05, 0) m over 0.16 s from (0, 0.25, 0).
    ball = stage.GetPrimAtPath("/tela/colliders/ball")
    arm = stage.GetPrimAtPath("/tela/colliders/arm")
    kinds = {p.GetName(): p.GetTypeName() for p in stage.GetPrimAtPath("/tela/colliders").GetChildren()}
    if kinds != {"ball": "Sphere", "arm": "Capsule", "block": "Cube", "floor": "Mesh"}:
        raise SystemExit(f"collider prims {kinds}")
    if UsdGeom.Sphere(ball).GetRadiusAttr().Get() != 0.12:
        raise SystemExit("the ball's radius is not 0.12 m")
    cache = UsdGeom.XformCache()
    for frame in frames:
        t = min(frame * FRAME_S / 0.16, 1.0)
        cache.SetTime(Usd.TimeCode(frame))
        centre = cache.GetLocalToWorldTransform(ball).Transform(Gf.Vec3d(0, 0, 0))
        close(centre, (0.1 * t, 0.25 + 0.05 * t, 0.0), 1e-12, f"frame {frame}: the ball's centre")
        # The arm turns about +Y by 40 degrees over 0.16 s about its middle (0, 0.35, 0.2);
        # its end b = middle + (0.3, 0, 0) at rest. USD's capsule runs along its local Z.
        m = cache.GetLocalToWorldTransform(arm)
        h = UsdGeom.Capsule(arm).GetHeightAttr().Get()
        end = m.Transform(Gf.Vec3d(0, 0, h / 2))
        a = math.radians(40.0 * t)
        close(end, (0.3 * math.cos(a), 0.35, 0.2 - 0.3 * math.sin(a)), 1e-9, f"frame {frame}: the arm's end")
    # The box: a Cube of size 2 scaled to its half extents, turned 30 degrees about Y.
    cache.SetTime(Usd.TimeCode(frames[0]))
    corner = cache.GetLocalToWorldTransform(stage.GetPrimAtPath("/tela/colliders/block")).Transform(Gf.Vec3d(1, 1, 1))
    a = math.radians(30.0)
    close(corner, (0.2 + 0.1 * math.cos(a) + 0.05 * math.sin(a), 0.2, -0.2 - 0.1 * math.sin(a) + 0.05 * math.cos(a)),
          1e-9, "the block's corner")
    print(f"{path}: collider prims and their transforms match the scene's keyframes")


if __name__ == "__main__":
    if len(sys.argv) < 4:
        raise SystemExit(__doc__)
    main(sys.argv[1], sys.argv[2], [int(f) for f in sys.argv[3:]])
