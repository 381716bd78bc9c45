"""Throughput of the cooparm environment run N-wide in parallel, one process per worker, against one
environment in this process: cooparm's ``BatchedVectorEnv`` (``gymnasium.make_vec`` of an id:
``workers`` processes, ``--envs-per-worker`` environments each, stepped per message), Gymnasium's
``AsyncVectorEnv`` (``vectorization_mode="async"``, one environment per process), and where
stable-baselines3 is installed cooparm's ``BatchedSubprocVecEnv`` and stable-baselines3's
``SubprocVecEnv`` (``make_vec_env``), and ``workers`` independent processes each stepping its own
environment (no traffic between them: the ceiling of any vector environment on the machine).

    .venv/bin/python scripts/bench_vector_env.py                      # track at fast, chord targets, 2 workers
    .venv/bin/python scripts/bench_vector_env.py --workers 2 --steps 2000 --rounds 3 --json out.json

Every measurement steps ``--steps`` environment steps in total (``--steps / workers`` vector steps)
with seeded uniform random actions in ``+-action_scale`` (0.1 by default: small chord targets, so
that episodes run their full 100 steps as a trained policy's do; resets included, autoreset), after
a warm-up of 100 vector steps; the rounds interleave the set-ups, and the ratio is of
the medians. CPU time per step (this process plus its workers, from ``/proc``) is printed beside:
``workers x`` its ratio to one environment's bounds what the workers could give on idle cores. The
machine's load from other processes counts against every set-up alike within a
round, not across rounds: read the ratio, not the absolute rates. Prints the rates, the ratios and
a verdict against ``--target`` (default 1.7x); exit status 0, or 1 under ``--check`` when a ratio misses the target.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time

import numpy as np


def one_env(args) -> float:
    from cooparm_mj.suite.gym_adapter import make

    env = make(args.task, preset=args.preset, action_space=args.action_space)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    for _ in range(100):  # warm-up: one 2 s episode of 20 ms steps
        _, _, term, trunc, _ = env.step(args.action_scale * rng.uniform(-1, 1, 6))
        if term or trunc:
            env.reset()
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(args.steps):
        _, _, term, trunc, _ = env.step(args.action_scale * rng.uniform(-1, 1, 6))
        if term or trunc:
            env.reset()
    rate = args.steps / (time.perf_counter() - t0)
    cpu = (time.process_time() - c0) / args.steps
    env.close()
    return rate, cpu


def independent(args) -> tuple[float, float]:
    """``workers`` processes each stepping its own environment (``one_env``) at once, no traffic
    between them: the ceiling any vector environment on this machine can reach. The rate is the sum
    of theirs (each timed over its own steps), the CPU per step their mean."""
    import multiprocessing

    with multiprocessing.get_context("spawn").Pool(args.workers) as pool:
        out = pool.map(one_env, [args] * args.workers)
    return sum(r for r, _ in out), sum(c for _, c in out) / len(out)


def gymnasium_async(args) -> float:
    import gymnasium

    import cooparm_mj  # noqa: F401 - registers the ids

    envs = gymnasium.make_vec(
        f"cooparm/{args.task}-{args.preset}-v0", num_envs=args.workers, vectorization_mode="async",
        action_space=args.action_space,
    )  # fmt: skip
    return _step_vector(envs, args, lambda a: envs.step(a))


def batched(args) -> float:
    """cooparm's ``BatchedVectorEnv`` through the ids' vector entry point: ``workers`` processes,
    ``--envs-per-worker`` environments each, stepped per message."""
    import gymnasium

    import cooparm_mj  # noqa: F401 - registers the ids

    envs = gymnasium.make_vec(
        f"cooparm/{args.task}-{args.preset}-v0", num_envs=args.workers * args.envs_per_worker,
        vectorization_mode="vector_entry_point", workers=args.workers, spin_s=args.spin_s, in_process=args.in_process,
        action_space=args.action_space,
    )  # fmt: skip
    return _step_vector(envs, args, lambda a: envs.step(a))


def sb3_batched(args) -> float:
    """cooparm's ``BatchedSubprocVecEnv`` (stable-baselines3's API) through ``make_vec_env``."""
    from cooparm_mj.suite.sb3 import BatchedSubprocVecEnv

    kwargs = {"workers": args.workers, "spin_s": args.spin_s, "in_process": args.in_process}
    return _sb3(args, BatchedSubprocVecEnv, args.workers * args.envs_per_worker, kwargs)


def sb3_subproc(args) -> float:
    from stable_baselines3.common.vec_env import SubprocVecEnv

    return _sb3(args, SubprocVecEnv, args.workers, {})


def _sb3(args, vec_env_cls, n_envs: int, vec_env_kwargs: dict) -> float:
    """``vec_env_cls`` of ``n_envs`` environments through stable-baselines3's ``make_vec_env``, stepped."""
    from stable_baselines3.common.env_util import make_vec_env

    venv = make_vec_env(
        f"cooparm_mj:cooparm/{args.task}-{args.preset}-v0", n_envs=n_envs, seed=0, vec_env_cls=vec_env_cls,
        vec_env_kwargs=vec_env_kwargs, env_kwargs={"action_space": args.action_space},
    )  # fmt: skip

    def step(a):
        venv.step_async(a)
        return venv.step_wait()

    return _step_vector(venv, args, step, gym_reset=False)


def _step_vector(envs, args, step, gym_reset: bool = True) -> float:
    rng = np.random.default_rng(0)
    if gym_reset:
        envs.reset(seed=0)
    else:
        envs.reset()
    n = envs.num_envs
    for _ in range(100):
        step(args.action_scale * rng.uniform(-1, 1, (n, 6)))
    k = max(1, args.steps // n)
    # the workers' CPU time: what they used over the warm-up plus the timed steps, from /proc (Linux)
    before = _children_cpu()
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(k):
        step(args.action_scale * rng.uniform(-1, 1, (n, 6)))
    rate = k * n / (time.perf_counter() - t0)
    cpu = (time.process_time() - c0 + _children_cpu(before)) / (k * n)
    envs.close()
    return rate, cpu


def _children_cpu(before: dict | None = None) -> float | dict:
    """CPU seconds (user + system) of this process's live descendants (the workers, and those of a
    forkserver), from ``/proc``; with ``before`` (an earlier reading), the seconds used since then
    by the descendants in both."""
    tick = os.sysconf("SC_CLK_TCK")
    parent, cpu = {}, {}
    for pid_dir in os.listdir("/proc"):
        if not pid_dir.isdigit():
            continue
        try:
            with open(f"/proc/{pid_dir}/stat") as fh:
                fields = fh.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parent[int(pid_dir)] = int(fields[1])
        cpu[int(pid_dir)] = (int(fields[11]) + int(fields[12])) / tick
    me, now = os.getpid(), {}
    for pid in cpu:
        p, seen = parent.get(pid), 0
        while p not in (None, 0, 1, me) and seen < 64:
            p, seen = parent.get(p), seen + 1
        if p == me and pid != me:
            now[pid] = cpu[pid]
    if before is None:
        return now
    return sum(v - before.get(pid, 0.0) for pid, v in now.items() if pid in before)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="track")
    ap.add_argument("--preset", default="fast")
    ap.add_argument("--action-space", default="chord")
    ap.add_argument(
        "--action-scale",
        type=float,
        default=0.1,
        help="actions uniform in +-this (0.1: chord targets within 2.5 cm of the nominal pose, full episodes)",
    )
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument(
        "--envs-per-worker", type=int, default=4, help="environments each BatchedVectorEnv worker steps per message"
    )
    ap.add_argument("--steps", type=int, default=2000, help="environment steps per measurement")
    ap.add_argument("--spin-s", type=float, default=0.01, help="the batched workers' polling time (spin_s), s")
    ap.add_argument(
        "--no-in-process", dest="in_process", action="store_false",
        help="the batched set-ups start --workers processes (default: this process steps the first block)",
    )  # fmt: skip
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--target", type=float, default=1.7)
    ap.add_argument("--check", action="store_true", help="exit 1 when a ratio misses --target")
    ap.add_argument("--json", default=None, help="write the measurements here")
    args = ap.parse_args(argv)
    try:
        import stable_baselines3  # noqa: F401

        setups = {"one env": one_env, "independent": independent, "BatchedVectorEnv": batched,
                  "AsyncVectorEnv": gymnasium_async, "BatchedSubprocVecEnv": sb3_batched,
                  "SubprocVecEnv": sb3_subproc}  # fmt: skip
    except ImportError:
        setups = {"one env": one_env, "independent": independent, "BatchedVectorEnv": batched,
                  "AsyncVectorEnv": gymnasium_async}  # fmt: skip
    rates: dict[str, list[float]] = {k: [] for k in setups}
    cpus: dict[str, list[float]] = {k: [] for k in setups}
    for r in range(args.rounds):
        for name, fn in setups.items():
            rate, cpu = fn(args)
            rates[name].append(rate)
            cpus[name].append(cpu)
            print(f"round {r + 1}: {name:<15} {rate:8.1f} steps/s, {1e3 * cpu:.2f} ms of CPU per step", flush=True)
    med = {k: statistics.median(v) for k, v in rates.items()}
    cpu_med = {k: statistics.median(v) for k, v in cpus.items()}
    ok = True
    print(f"{args.task} at {args.preset}, {args.action_space} actions, {args.workers} workers, "
          f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}:")  # fmt: skip
    for name, value in med.items():
        if name == "one env":
            print(f"  one env (this process)  {value:8.1f} steps/s (median of {args.rounds})")
            continue
        ratio = value / med["one env"]
        ok &= ratio >= args.target
        verdict = "meets" if ratio >= args.target else "MISSES"
        print(f"  {name:<22}  {value:8.1f} steps/s, {ratio:.2f}x one env: {verdict} the {args.target}x target")
        bound = args.workers * cpu_med["one env"] / cpu_med[name]
        print(
            f"  {'':<22}  CPU per step {1e3 * cpu_med[name]:.2f} ms against {1e3 * cpu_med['one env']:.2f} ms: "
            f"on {args.workers} idle cores at most {bound:.2f}x (workers x CPU ratio, not a measurement)"
        )
    if args.json:
        import gymnasium

        with open(args.json, "w") as fh:
            json.dump({"rates": rates, "median": med, "cpu_s_per_step": cpus, "cpu_median": cpu_med,
                       "workers": args.workers, "steps": args.steps, "envs_per_worker": args.envs_per_worker,
                       "spin_s": args.spin_s, "in_process": args.in_process,
                       "task": args.task, "preset": args.preset, "action_space": args.action_space,
                       "cpus": os.cpu_count(), "load_average_1min": os.getloadavg()[0],
                       "python": platform.python_version(), "gymnasium": gymnasium.__version__},
                      fh, indent=1)  # fmt: skip
    return 1 if (args.check and not ok) else 0


if __name__ == "__main__":
    sys.exit(main())
