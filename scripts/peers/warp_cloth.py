"""The bench workload (cloth.py) in NVIDIA Warp on its CPU device, f32.

The same scheme as taichi_cloth.py: one kernel launch per RK4 stage, each
point gathering its springs' forces (no atomics), the last stage with the
state update and ray-sphere. The stencil is an array of (di, dj, rest, k, c)
rows, walked in a loop; what every stage reads besides its input is one
`Grid` struct.
"""

import numpy as np
import warp as wp


@wp.struct
class Grid:
    """What every stage reads besides its input: the grid, the state, the
    sums, the stencil and the body."""

    nx: int
    ny: int
    x: wp.array(dtype=wp.vec3)
    v: wp.array(dtype=wp.vec3)
    sx: wp.array(dtype=wp.vec3)
    sv: wp.array(dtype=wp.vec3)
    sten_d: wp.array(dtype=wp.vec2i)
    sten_p: wp.array(dtype=wp.vec3)
    inv_mass: wp.array(dtype=float)
    free: wp.array(dtype=float)
    g: wp.vec3


@wp.func
def accel(c: Grid, p: int, xi: wp.array(dtype=wp.vec3), vi: wp.array(dtype=wp.vec3)):
    i = p % c.nx
    j = p // c.nx
    f = wp.vec3(0.0, 0.0, 0.0)
    for s in range(c.sten_d.shape[0]):
        off = c.sten_d[s]
        ii = i + off[0]
        jj = j + off[1]
        if ii >= 0 and ii < c.nx and jj >= 0 and jj < c.ny:
            q = jj * c.nx + ii
            prm = c.sten_p[s]
            d = xi[p] - xi[q]
            length = wp.length(d)
            u = d / length
            closing = wp.dot(vi[p] - vi[q], u)
            f = f - (prm[1] * (length - prm[0]) + prm[2] * closing) * u
    return f * c.inv_mass[p] + c.g * c.free[p]


@wp.kernel
def stage(
    c: Grid,
    xi: wp.array(dtype=wp.vec3),
    vi: wp.array(dtype=wp.vec3),
    xo: wp.array(dtype=wp.vec3),
    vo: wp.array(dtype=wp.vec3),
    w: float,
    h: float,
):
    p = wp.tid()
    a = accel(c, p, xi, vi)
    c.sx[p] = c.sx[p] + w * vi[p]
    c.sv[p] = c.sv[p] + w * a
    xo[p] = c.x[p] + h * vi[p]
    vo[p] = c.v[p] + h * a


@wp.kernel
def finish(
    c: Grid,
    xi: wp.array(dtype=wp.vec3),
    vi: wp.array(dtype=wp.vec3),
    xo: wp.array(dtype=wp.vec3),
    vo: wp.array(dtype=wp.vec3),
    dt: float,
    center: wp.vec3,
    big_r: float,
):
    p = wp.tid()
    a = accel(c, p, xi, vi)
    p0 = c.x[p]
    pos = p0 + dt / 6.0 * (c.sx[p] + vi[p])
    vel = c.v[p] + dt / 6.0 * (c.sv[p] + a)
    c.sx[p] = wp.vec3(0.0, 0.0, 0.0)
    c.sv[p] = wp.vec3(0.0, 0.0, 0.0)
    rel = pos - center
    if c.free[p] > 0.0 and wp.dot(rel, rel) < big_r * big_r:
        # Ray-sphere (eqs. 8-12): the step's entry point, else radial projection.
        r0 = p0 - center
        d = pos - p0
        qa = wp.dot(d, d)
        qb = 2.0 * wp.dot(d, r0)
        qe = wp.dot(r0, r0) - big_r * big_r
        disc = qb * qb - 4.0 * qa * qe
        hit = rel / wp.length(rel) * big_r
        if qa > 0.0 and disc >= 0.0:
            sgn = 1.0
            if qb < 0.0:
                sgn = -1.0
            q = -0.5 * (qb + sgn * wp.sqrt(disc))
            if q != 0.0:
                t0 = q / qa
                t1 = qe / q
                lo = wp.min(t0, t1)
                hi = wp.max(t0, t1)
                if lo >= 0.0 and lo <= 1.0:
                    hit = r0 + lo * d
                elif hi >= 0.0 and hi <= 1.0:
                    hit = r0 + hi * d
        nrm = hit / wp.length(hit)
        vn = wp.dot(vel, nrm)
        if vn < 0.0:
            vel = vel - 2.0 * vn * nrm
        pos = center + hit
    c.x[p] = pos
    c.v[p] = vel
    xo[p] = pos
    vo[p] = vel


class WarpCloth:
    def __init__(self, cloth, threads):
        wp.config.quiet = True
        wp.init()
        dev = "cpu"
        n = cloth.points
        arr = lambda a: wp.array(a.astype(np.float32), dtype=wp.vec3, device=dev)  # noqa: E731
        zeros = np.zeros((n, 3))
        c = Grid()
        c.nx, c.ny = cloth.nx, cloth.ny
        c.x, c.v, c.sx, c.sv = arr(cloth.positions), arr(zeros), arr(zeros), arr(zeros)
        sten = cloth.stencil()
        c.sten_d = wp.array(np.array([s[:2] for s in sten], dtype=np.int32), dtype=wp.vec2i, device=dev)
        c.sten_p = wp.array(np.array([s[2:] for s in sten], dtype=np.float32), dtype=wp.vec3, device=dev)
        c.inv_mass = wp.array(cloth.inv_mass.astype(np.float32), dtype=float, device=dev)
        c.free = wp.array(cloth.free.astype(np.float32), dtype=float, device=dev)
        c.g = wp.vec3(*cloth.gravity)
        self.grid = c
        xs = [arr(cloth.positions), arr(cloth.positions)]
        vs = [arr(zeros), arr(zeros)]
        dt = float(cloth.dt)
        # Warp's CPU device runs a launch on one thread.
        self.threads = 1
        # Recorded launches: replaying them skips most of `wp.launch`'s Python work.
        rec = lambda k, args: wp.launch(k, dim=n, inputs=args, device=dev, record_cmd=True)  # noqa: E731
        self.cmds = [
            rec(stage, [c, xs[0], vs[0], xs[1], vs[1], 1.0, 0.5 * dt]),
            rec(stage, [c, xs[1], vs[1], xs[0], vs[0], 2.0, 0.5 * dt]),
            rec(stage, [c, xs[0], vs[0], xs[1], vs[1], 2.0, dt]),
            rec(finish, [c, xs[1], vs[1], xs[0], vs[0], dt, wp.vec3(*cloth.center), float(cloth.big_r)]),
        ]

    def step(self, k):
        for _ in range(k):
            for cmd in self.cmds:
                cmd.launch()

    def sync(self):
        wp.synchronize()

    def positions(self):
        return self.grid.x.numpy().astype(np.float64)
