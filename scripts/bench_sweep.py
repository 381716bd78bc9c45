"""Benchmark of ``cooparm sweep`` (not a test): a sweep of short runs (``--samples`` samples of the
design box, smc-sat, ``--duration`` s of the point-to-point scenario each) with 1 and 2 local workers
and with Ray (2 workers, a local cluster that the sweep starts and stops: both are inside the
timing). Every leg is timed the same way, around ``run_sweep``. Prints the wall time of every
repetition with where it went (Ray: cluster start, first and last row, cluster stop; local: first
and last row), the medians and the ratios speed-up = t(local, 1) / t(local, 2) and ray/local =
t(ray, 2) / t(local, 2). ``--join`` adds, after those repetitions, a leg that joins a Ray cluster
started once beforehand (its start and stop are then outside the timing; reported apart).

    python scripts/bench_sweep.py [--repeat 3] [--duration 0.5] [--samples 16] [--join] [--no-ray]

The README's Benchmarks section holds the figures this gave, with the versions they were measured on.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from cooparm_mj.experiments.sweep import load_sweep_config, ray_backend, run_sweep
from cooparm_mj.experiments.sweep import table as sweep_table

# the cluster of the --join leg, started (with the settings of a sweep's own) in a process of its own
# and stopped when its stdin closes
_CLUSTER = """
import sys
import ray
from cooparm_mj.experiments.sweep.ray_backend import _start_ray, _stop_ray
how = _start_ray(None, int(sys.argv[1]))
print(ray.get_runtime_context().gcs_address, flush=True)
sys.stdin.read()
_stop_ray(how)
"""


class Phases:
    """Timestamps inside one ``run_sweep`` call: cluster start/stop (Ray) and the first/last row."""

    def __init__(self) -> None:
        self.t: dict[str, float] = {}
        start, stop, write = ray_backend._start_ray, ray_backend._stop_ray, sweep_table.TableWriter.write

        def _start(*a, **k):
            t0 = time.perf_counter()
            how = start(*a, **k)
            self.t["start"] = time.perf_counter() - t0
            return how

        def _stop(*a, **k):
            t0 = time.perf_counter()
            stop(*a, **k)
            self.t["stop"] = time.perf_counter() - t0

        def _write(writer, row):
            now = time.perf_counter() - self.t0
            self.t.setdefault("first row", now)
            self.t["last row"] = now
            return write(writer, row)

        ray_backend._start_ray, ray_backend._stop_ray, sweep_table.TableWriter.write = _start, _stop, _write

    def begin(self) -> None:
        self.t.clear()
        self.t0 = time.perf_counter()

    def describe(self) -> str:
        parts = [f"{k} {self.t[k]:.2f}" for k in ("start", "first row", "last row", "stop") if k in self.t]
        return "(" + ", ".join(parts) + ")"


def timed(config, phases: Phases, backend: str, workers: int, address: str | None = None) -> float:
    with tempfile.TemporaryDirectory() as out:
        phases.begin()
        t0 = time.perf_counter()
        run_sweep(config, Path(out), backend=backend, workers=workers, address=address, plots=False)
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--duration", type=float, default=0.5)
    ap.add_argument("--samples", type=int, default=16)
    ap.add_argument("--no-ray", action="store_true")
    ap.add_argument("--join", action="store_true", help="also time Ray joining an already running cluster")
    args = ap.parse_args()
    config = load_sweep_config(samples=args.samples, duration=args.duration, controllers=("smc-sat",))
    phases = Phases()
    legs = [("local", 1), ("local", 2)] + ([] if args.no_ray else [("ray", 2)])
    times: dict[tuple[str, int], list[float]] = {leg: [] for leg in legs}
    for rep in range(args.repeat):
        for leg in legs:
            t = timed(config, phases, *leg)
            times[leg].append(t)
            print(f"rep {rep + 1}: {leg[0]:<5} workers={leg[1]}  {t:7.2f} s  {phases.describe()}", flush=True)
    if args.join and not args.no_ray:
        cluster = subprocess.Popen(
            [sys.executable, "-c", _CLUSTER, "2"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
        )
        try:
            address = cluster.stdout.readline().strip()
            times[("ray, joined", 2)] = []
            for rep in range(args.repeat):
                t = timed(config, phases, "ray", 2, address=address)
                times[("ray, joined", 2)].append(t)
                print(f"rep {rep + 1}: ray, joining {address}  {t:7.2f} s  {phases.describe()}", flush=True)
        finally:
            cluster.stdin.close()
            cluster.wait(timeout=60)
            cluster.stdout.close()
    med = {leg: statistics.median(v) for leg, v in times.items()}
    print(f"\n{args.samples} runs x {args.duration:g} s simulated, medians of {args.repeat}:")
    for leg, m in med.items():
        print(f"  {leg[0]:<11} workers={leg[1]}  {m:7.2f} s")
    print(f"speed-up local 2 vs 1 workers: {med[('local', 1)] / med[('local', 2)]:.2f}x (target >= 1.8x)")
    if not args.no_ray:
        print(f"ray / local (2 workers):       {med[('ray', 2)] / med[('local', 2)]:.3f} (target within 15 %)")
    if ("ray, joined", 2) in med:
        print(f"ray joining a running cluster / local (2 workers): {med[('ray, joined', 2)] / med[('local', 2)]:.3f}")


if __name__ == "__main__":
    main()
