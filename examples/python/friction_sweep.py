"""Slide acceleration against friction on the `slope` preset.

The `slope` preset lays a free cloth on a floor with gravity tilted by 20
degrees. Coulomb friction mu lets it slide with acceleration
a = g (sin 20 - mu cos 20) while mu < tan 20 = 0.364, and holds it still
above. This sweeps mu, measures a from the cloth's mean position
(x(t) = a t^2 / 2 from rest) and plots it against the law.

    python examples/python/friction_sweep.py [--engine ray] [--out friction_sweep.png]

The plot is a PNG through matplotlib when it is installed, else an SVG
written by hand. The table goes to the same name with .csv.
"""

import argparse
import math
import pathlib

import tela

G = 9.80665
TILT = math.radians(20.0)
FRAMES = 100  # 100 frames of 50 steps of 0.1 ms: 0.5 s of sliding


def mean_x(sim):
    """The cloth's mean x in m, along the slope's downhill direction."""
    return float(sim.positions()[:, 0].mean())


def law(mu):
    return max(G * (math.sin(TILT) - mu * math.cos(TILT)), 0.0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--engine", default="local", choices=["local", "ray"])
    ap.add_argument("--out", default="friction_sweep.png")
    ap.add_argument("--points", type=int, default=12, help="values of mu from 0 to 0.55")
    args = ap.parse_args()

    mus = [0.55 * k / (args.points - 1) for k in range(args.points)]
    rows = tela.sweep("slope", {"collider.0.friction": mus}, frames=FRAMES, metrics=[mean_x], engine=args.engine, as_frame=False)
    x0 = mean_x(tela.Simulation("slope"))
    t = FRAMES * tela.validate("slope")["solver"]["substeps"] * tela.validate("slope")["solver"]["dt_s"]
    table = []
    for r in rows:
        if r["error"]:
            print(f"mu = {r['collider.0.friction']:.3f}: {r['error']}")
            continue
        # Along the slope the cloth's mean moves along x (the floor's tangent downhill).
        a = 2.0 * (r["mean_x"] - x0) / t**2
        table.append((r["collider.0.friction"], a, law(r["collider.0.friction"])))
    out = pathlib.Path(args.out)
    out.with_suffix(".csv").write_text(
        "mu,measured_m_s2,law_m_s2\n" + "".join(f"{mu:.6f},{a:.6f},{b:.6f}\n" for mu, a, b in table)
    )
    for mu, a, b in table:
        print(f"mu = {mu:.3f}: a = {a:.4f} m/s^2 (law {b:.4f})")
    written = plot(table, out)
    print(f"wrote {written} and {out.with_suffix('.csv')}")


def plot(table, out):
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return svg(table, out.with_suffix(".svg"))
    mus = [r[0] for r in table]
    fine = [0.55 * k / 200 for k in range(201)]
    fig, ax = plt.subplots(figsize=(6, 4), dpi=120)
    ax.plot(fine, [law(m) for m in fine], "-", color="0.5", label="g (sin 20° − μ cos 20°)")
    ax.plot(mus, [r[1] for r in table], "o", color="C0", label="tela, slope preset")
    ax.axvline(math.tan(TILT), ls=":", color="0.6")
    ax.set_xlabel("friction μ")
    ax.set_ylabel("slide acceleration (m/s²)")
    ax.set_title("Cloth sliding down a 20° slope")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out)
    return out


def svg(table, out):
    """A plain SVG scatter plot with the law as a line (no dependencies)."""
    w, h, m = 560, 380, 50
    amax = G * math.sin(TILT) * 1.1

    def xy(mu, a):
        return m + (w - 2 * m) * mu / 0.55, h - m - (h - 2 * m) * a / amax

    line = " ".join("%.1f,%.1f" % xy(0.55 * k / 100, law(0.55 * k / 100)) for k in range(101))
    dots = "".join('<circle cx="%.1f" cy="%.1f" r="4" fill="#1f77b4"/>' % xy(mu, a) for mu, a, _ in table)
    ticks = "".join(
        f'<text x="{xy(mu, 0)[0]:.1f}" y="{h - m + 18}" font-size="12" text-anchor="middle">{mu:.1f}</text>'
        for mu in (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)
    ) + "".join(
        f'<text x="{m - 8}" y="{xy(0, a)[1] + 4:.1f}" font-size="12" text-anchor="end">{a:.1f}</text>'
        for a in (0.0, 1.0, 2.0, 3.0)
    )
    out.write_text(
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}">'
        f'<rect width="{w}" height="{h}" fill="white"/>'
        f'<path d="M{m},{m} V{h - m} H{w - m}" stroke="black" fill="none"/>'
        f'<polyline points="{line}" stroke="gray" fill="none"/>{dots}{ticks}'
        f'<text x="{w / 2}" y="{h - 10}" font-size="13" text-anchor="middle">friction mu</text>'
        f'<text x="14" y="{h / 2}" font-size="13" transform="rotate(-90 14 {h / 2})" text-anchor="middle">'
        "slide acceleration (m/s^2)</text>"
        f'<text x="{w / 2}" y="24" font-size="14" text-anchor="middle">Cloth sliding down a 20 degree slope</text>'
        "</svg>"
    )
    return out


if __name__ == "__main__":
    main()
