"""Benchmark of ``cooparm sweep`` (not a test): a 16-run sweep of short runs (16 samples of the
design box, smc-sat, 0.5 s of the point-to-point scenario each) with 1 and 2 local workers and with
Ray (2 workers, local cluster). Prints the wall time of every repetition, the medians and the ratios
speed-up = t(local, 1) / t(local, 2) and ray/local = t(ray, 2) / t(local, 2).

    python scripts/bench_sweep.py [--repeat 3] [--duration 0.5] [--samples 16]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from cooparm_mj.sweep import load_sweep_config, run_sweep


def timed(config, backend: str, workers: int) -> float:
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        run_sweep(config, Path(out), backend=backend, workers=workers, plots=False)
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--duration", type=float, default=0.5)
    ap.add_argument("--samples", type=int, default=16)
    ap.add_argument("--no-ray", action="store_true")
    args = ap.parse_args()
    config = load_sweep_config(samples=args.samples, duration=args.duration, controllers=("smc-sat",))
    legs = [("local", 1), ("local", 2)] + ([] if args.no_ray else [("ray", 2)])
    times: dict[tuple[str, int], list[float]] = {leg: [] for leg in legs}
    for rep in range(args.repeat):
        for leg in legs:
            t = timed(config, *leg)
            times[leg].append(t)
            print(f"rep {rep + 1}: {leg[0]:<5} workers={leg[1]}  {t:7.2f} s", flush=True)
    med = {leg: statistics.median(v) for leg, v in times.items()}
    print(f"\n{args.samples} runs x {args.duration:g} s simulated, medians of {args.repeat}:")
    for leg, m in med.items():
        print(f"  {leg[0]:<5} workers={leg[1]}  {m:7.2f} s")
    print(f"speed-up local 2 vs 1 workers: {med[('local', 1)] / med[('local', 2)]:.2f}x (target >= 1.8x)")
    if not args.no_ray:
        print(f"ray / local (2 workers):       {med[('ray', 2)] / med[('local', 2)]:.3f} (target within 15 %)")


if __name__ == "__main__":
    main()
