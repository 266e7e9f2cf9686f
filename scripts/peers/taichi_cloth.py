"""The bench workload (cloth.py) in Taichi on its CPU backend, f32.

Each RK4 stage is one kernel over the points: a point gathers the forces of
its springs from the stage input (each spring evaluated at both its ends, no
atomics), adds its `w k` to the sums and writes the next stage's input; the
last stage also updates the state and applies ray-sphere, so a step is four
launches.
"""

import numpy as np
import taichi as ti


class TaichiCloth:
    def __init__(self, cloth, threads):
        ti.init(arch=ti.cpu, cpu_max_num_threads=threads, default_fp=ti.f32, offline_cache=True, log_level=ti.WARN)
        n, nx, ny = cloth.points, cloth.nx, cloth.ny
        vec = lambda: ti.Vector.field(3, ti.f32, n)  # noqa: E731
        self.x, self.v = vec(), vec()
        self.xs = [vec(), vec()]
        self.vs = [vec(), vec()]
        self.sx, self.sv = vec(), vec()
        self.inv_mass = ti.field(ti.f32, n)
        self.free = ti.field(ti.f32, n)
        self.x.from_numpy(cloth.positions.astype(np.float32))
        self.inv_mass.from_numpy(cloth.inv_mass.astype(np.float32))
        self.free.from_numpy(cloth.free.astype(np.float32))
        for f in (self.xs[0], self.xs[1]):
            f.copy_from(self.x)
        stencil = cloth.stencil()
        g = ti.Vector(list(cloth.gravity))
        c = ti.Vector(list(cloth.center))
        big_r = cloth.big_r
        dt = cloth.dt
        x, v, sx, sv, inv_mass, free = self.x, self.v, self.sx, self.sv, self.inv_mass, self.free

        @ti.func
        def accel(p, xi: ti.template(), vi: ti.template()):
            i, j = p % nx, p // nx
            f = ti.Vector([0.0, 0.0, 0.0])
            for s in ti.static(range(len(stencil))):
                di, dj, rest, k, damp = stencil[s]
                ii, jj = i + di, j + dj
                if 0 <= ii < nx and 0 <= jj < ny:
                    q = jj * nx + ii
                    d = xi[p] - xi[q]
                    length = d.norm()
                    u = d / length
                    closing = (vi[p] - vi[q]).dot(u)
                    f += -(k * (length - rest) + damp * closing) * u
            return f * inv_mass[p] + g * free[p]

        @ti.kernel
        def stage(xi: ti.template(), vi: ti.template(), xo: ti.template(), vo: ti.template(), w: ti.f32, h: ti.f32):
            for p in range(n):
                a = accel(p, xi, vi)
                sx[p] += w * vi[p]
                sv[p] += w * a
                xo[p] = x[p] + h * vi[p]
                vo[p] = v[p] + h * a

        @ti.kernel
        def finish(xi: ti.template(), vi: ti.template(), xo: ti.template(), vo: ti.template()):
            for p in range(n):
                a = accel(p, xi, vi)
                p0 = x[p]
                pos = p0 + dt / 6.0 * (sx[p] + vi[p])
                vel = v[p] + dt / 6.0 * (sv[p] + a)
                sx[p] = ti.Vector([0.0, 0.0, 0.0])
                sv[p] = ti.Vector([0.0, 0.0, 0.0])
                rel = pos - c
                if free[p] > 0.0 and rel.dot(rel) < big_r * big_r:
                    # Ray-sphere (eqs. 8-12): the step's entry point, else radial projection.
                    r0 = p0 - c
                    d = pos - p0
                    qa = d.dot(d)
                    qb = 2.0 * d.dot(r0)
                    qe = r0.dot(r0) - big_r * big_r
                    disc = qb * qb - 4.0 * qa * qe
                    hit = rel / rel.norm() * big_r
                    if qa > 0.0 and disc >= 0.0:
                        sgn = 1.0 if qb >= 0.0 else -1.0
                        q = -0.5 * (qb + sgn * ti.sqrt(disc))
                        if q != 0.0:
                            t0, t1 = q / qa, qe / q
                            lo, hi = ti.min(t0, t1), ti.max(t0, t1)
                            if 0.0 <= lo <= 1.0:
                                hit = r0 + lo * d
                            elif 0.0 <= hi <= 1.0:
                                hit = r0 + hi * d
                    nrm = hit / hit.norm()
                    vn = vel.dot(nrm)
                    if vn < 0.0:
                        vel -= 2.0 * vn * nrm
                    pos = c + hit
                x[p] = pos
                v[p] = vel
                xo[p] = pos
                vo[p] = vel

        self._stage, self._finish = stage, finish
        self.dt = dt

    def step(self, k):
        xs, vs, dt = self.xs, self.vs, self.dt
        for _ in range(k):
            # Stage input in buffer 0 at the step's start (the state itself).
            self._stage(xs[0], vs[0], xs[1], vs[1], 1.0, 0.5 * dt)
            self._stage(xs[1], vs[1], xs[0], vs[0], 2.0, 0.5 * dt)
            self._stage(xs[0], vs[0], xs[1], vs[1], 2.0, dt)
            self._finish(xs[1], vs[1], xs[0], vs[0])

    def sync(self):
        ti.sync()

    def positions(self):
        return self.x.to_numpy().astype(np.float64)
