"""Times tela's bench workload in Taichi and Warp (CPU) beside `tela bench`,
in one run on one machine, and checks each peer against tela's f64 run.

    python scripts/peers/bench_peers.py --tela target/release/tela --sizes 32,128,512 --threads 2 --json OUT.json

Per round and size: `tela bench` (its dt, the stable one at large sizes, is
used for the peers too), then each peer's median steps/s; the ratio is tela's
over the best peer's, and the summary gives its median and least over rounds.
Before timing, each peer runs `--check-frames` frames of the 32 x 32 scene
(into contact at the default) and its largest distance from tela's f64
positions is reported: f32 rounding gives ~1e-4 m there, a wrong spring or
contact centimetres.
"""

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cloth as workload  # noqa: E402


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def tela_bench(tela, n, threads, seconds, runs):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "b.json")
        cmd = [tela, "bench", "--sizes", str(n), "--threads", str(threads), "--runs", str(runs),
               "--seconds", str(seconds), "--json", out]
        subprocess.run(cmd, check=True, capture_output=True)
        with open(out) as f:
            r = json.load(f)["results"][0]
    return r


def make(peer, cloth, threads):
    if peer == "taichi":
        from taichi_cloth import TaichiCloth

        return TaichiCloth(cloth, threads)
    from warp_cloth import WarpCloth

    return WarpCloth(cloth, threads)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tela", default=os.path.join(workload.ROOT, "target", "release", "tela"))
    ap.add_argument("--sizes", default="32,128,512")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seconds", type=float, default=0.3)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--peers", default="taichi,warp")
    ap.add_argument("--rounds", type=int, default=3, help="times to repeat the timings, interleaved")
    ap.add_argument("--check-frames", type=int, default=150, help="frames of the 32 x 32 check (0: none)")
    ap.add_argument("--json")
    a = ap.parse_args()
    peers = a.peers.split(",")
    sizes = [int(s) for s in a.sizes.split(",")]
    report = {"cpu": cpu_model(), "threads": a.threads, "checks": {}, "sizes": []}
    print(f"cpu: {report['cpu']}, threads {a.threads}")

    if a.check_frames > 0:
        base = workload.load(32)
        for peer in peers:
            # Each peer in its own process: Taichi and Warp each hold a runtime per process.
            gap = run_child(a, peer, "check", 32, base.dt)
            report["checks"][peer] = {"frames": a.check_frames, "max_distance_m": gap}
            print(f"check {peer}: {a.check_frames} frames of 32 x 32, max distance from tela f64 {gap:.3e} m")

    # Rounds interleave tela and the peers, so that a shared machine's swings
    # reach all of them alike; each round's ratio is of figures taken minutes apart.
    for r in range(a.rounds):
        for n in sizes:
            t = tela_bench(a.tela, n, a.threads, a.seconds, a.runs)
            row = {"round": r + 1, "n": n, "dt_s": t["dt_s"],
                   "tela": {"steps_per_s": t["steps_per_s"], "min": t["steps_per_s_min"],
                            "max": t["steps_per_s_max"], "simd": t.get("simd"), "threads": t["threads"]}}
            line = f"round {r + 1}: {n:>4} x {n:<4} tela {t['steps_per_s']:>9.0f}"
            for peer in peers:
                row[peer] = run_child(a, peer, "time", n, t["dt_s"])
                line += f"  {peer} {row[peer]['steps_per_s']:>9.0f}"
            best = max(peers, key=lambda p: row[p]["steps_per_s"])
            row["best_peer"] = best
            row["ratio"] = t["steps_per_s"] / row[best]["steps_per_s"]
            print(f"{line}  tela / best peer ({best}) {row['ratio']:.2f}x")
            report["sizes"].append(row)
    for n in sizes:
        ratios = sorted(row["ratio"] for row in report["sizes"] if row["n"] == n)
        report.setdefault("summary", []).append({"n": n, "ratio_min": ratios[0], "ratio_median": ratios[len(ratios) // 2]})
        print(f"{n:>4} x {n:<4} tela / best peer over {len(ratios)} rounds: median {ratios[len(ratios) // 2]:.2f}x, "
              f"least {ratios[0]:.2f}x")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(report, f, indent=2)
        print(f"wrote {a.json}")


def run_child(a, peer, what, n, dt):
    cmd = [sys.executable, os.path.abspath(__file__), "--child", peer, what, str(n), repr(dt), str(a.threads),
           str(a.seconds), str(a.runs), str(a.check_frames), a.tela]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def child(peer, what, n, dt, threads, seconds, runs, frames, tela):
    cloth = workload.load(n, dt)
    sim = make(peer, cloth, threads)
    if what == "check":

        def run(steps):
            sim.step(steps)
            sim.sync()
            return sim.positions()

        return workload.reference_gap(tela, run, cloth, frames)
    return workload.time_steps(sim.step, sim.sync, seconds, runs)


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--child":
        peer, what, n, dt, threads, seconds, runs, frames, tela = sys.argv[2:11]
        res = child(peer, what, int(n), float(dt), int(threads), float(seconds), int(runs), int(frames), tela)
        print(json.dumps(res))
    else:
        main()
