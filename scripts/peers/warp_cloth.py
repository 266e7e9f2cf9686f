"""The bench workload (cloth.py) in NVIDIA Warp on its CPU device, f32.

The same scheme as taichi_cloth.py: one kernel launch per RK4 stage, each
point gathering its springs' forces (no atomics), the last stage with the
state update and ray-sphere. The stencil is an array of (di, dj, rest, k, c)
rows, walked in a loop.
"""

import numpy as np
import warp as wp


@wp.func
def accel(
    p: int,
    nx: int,
    ny: int,
    xi: wp.array(dtype=wp.vec3),
    vi: wp.array(dtype=wp.vec3),
    sten_d: wp.array(dtype=wp.vec2i),
    sten_p: wp.array(dtype=wp.vec3),
    inv_mass: wp.array(dtype=float),
    free: wp.array(dtype=float),
    g: wp.vec3,
):
    i = p % nx
    j = p // nx
    f = wp.vec3(0.0, 0.0, 0.0)
    for s in range(sten_d.shape[0]):
        off = sten_d[s]
        ii = i + off[0]
        jj = j + off[1]
        if ii >= 0 and ii < nx and jj >= 0 and jj < ny:
            q = jj * nx + ii
            prm = sten_p[s]
            d = xi[p] - xi[q]
            length = wp.length(d)
            u = d / length
            closing = wp.dot(vi[p] - vi[q], u)
            f = f - (prm[1] * (length - prm[0]) + prm[2] * closing) * u
    return f * inv_mass[p] + g * free[p]


@wp.kernel
def stage(
    nx: int,
    ny: int,
    xi: wp.array(dtype=wp.vec3),
    vi: wp.array(dtype=wp.vec3),
    xo: wp.array(dtype=wp.vec3),
    vo: wp.array(dtype=wp.vec3),
    x: wp.array(dtype=wp.vec3),
    v: wp.array(dtype=wp.vec3),
    sx: wp.array(dtype=wp.vec3),
    sv: wp.array(dtype=wp.vec3),
    sten_d: wp.array(dtype=wp.vec2i),
    sten_p: wp.array(dtype=wp.vec3),
    inv_mass: wp.array(dtype=float),
    free: wp.array(dtype=float),
    g: wp.vec3,
    w: float,
    h: float,
):
    p = wp.tid()
    a = accel(p, nx, ny, xi, vi, sten_d, sten_p, inv_mass, free, g)
    sx[p] = sx[p] + w * vi[p]
    sv[p] = sv[p] + w * a
    xo[p] = x[p] + h * vi[p]
    vo[p] = v[p] + h * a


@wp.kernel
def finish(
    nx: int,
    ny: int,
    xi: wp.array(dtype=wp.vec3),
    vi: wp.array(dtype=wp.vec3),
    xo: wp.array(dtype=wp.vec3),
    vo: wp.array(dtype=wp.vec3),
    x: wp.array(dtype=wp.vec3),
    v: wp.array(dtype=wp.vec3),
    sx: wp.array(dtype=wp.vec3),
    sv: wp.array(dtype=wp.vec3),
    sten_d: wp.array(dtype=wp.vec2i),
    sten_p: wp.array(dtype=wp.vec3),
    inv_mass: wp.array(dtype=float),
    free: wp.array(dtype=float),
    g: wp.vec3,
    dt: float,
    c: wp.vec3,
    big_r: float,
):
    p = wp.tid()
    a = accel(p, nx, ny, xi, vi, sten_d, sten_p, inv_mass, free, g)
    p0 = x[p]
    pos = p0 + dt / 6.0 * (sx[p] + vi[p])
    vel = v[p] + dt / 6.0 * (sv[p] + a)
    sx[p] = wp.vec3(0.0, 0.0, 0.0)
    sv[p] = wp.vec3(0.0, 0.0, 0.0)
    rel = pos - c
    if free[p] > 0.0 and wp.dot(rel, rel) < big_r * big_r:
        # Ray-sphere (eqs. 8-12): the step's entry point, else radial projection.
        r0 = p0 - c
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
        pos = c + hit
    x[p] = pos
    v[p] = vel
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
        self.x, self.v = arr(cloth.positions), arr(zeros)
        self.xs = [arr(cloth.positions), arr(cloth.positions)]
        self.vs = [arr(zeros), arr(zeros)]
        self.sx, self.sv = arr(zeros), arr(zeros)
        sten = cloth.stencil()
        self.sten_d = wp.array(np.array([s[:2] for s in sten], dtype=np.int32), dtype=wp.vec2i, device=dev)
        self.sten_p = wp.array(np.array([s[2:] for s in sten], dtype=np.float32), dtype=wp.vec3, device=dev)
        self.inv_mass = wp.array(cloth.inv_mass.astype(np.float32), dtype=float, device=dev)
        self.free = wp.array(cloth.free.astype(np.float32), dtype=float, device=dev)
        self.g = wp.vec3(*cloth.gravity)
        self.c = wp.vec3(*cloth.center)
        self.big_r = float(cloth.big_r)
        self.n, self.nx, self.ny, self.dt, self.dev = n, cloth.nx, cloth.ny, float(cloth.dt), dev
        # Warp's CPU device runs a launch on one thread.
        self.threads = 1
        # Recorded launches: replaying them skips most of `wp.launch`'s Python work.
        a01, a10 = self._common(0, 1), self._common(1, 0)
        rec = lambda k, args: wp.launch(k, dim=n, inputs=args, device=dev, record_cmd=True)  # noqa: E731
        self.cmds = [
            rec(stage, a01 + [1.0, 0.5 * self.dt]),
            rec(stage, a10 + [2.0, 0.5 * self.dt]),
            rec(stage, a01 + [2.0, self.dt]),
            rec(finish, a10 + [self.dt, self.c, self.big_r]),
        ]

    def _common(self, i, o):
        return [self.nx, self.ny, self.xs[i], self.vs[i], self.xs[o], self.vs[o], self.x, self.v, self.sx, self.sv,
                self.sten_d, self.sten_p, self.inv_mass, self.free, self.g]

    def step(self, k):
        for _ in range(k):
            for cmd in self.cmds:
                cmd.launch()

    def sync(self):
        wp.synchronize()

    def positions(self):
        return self.x.numpy().astype(np.float64)
