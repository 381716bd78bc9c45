"""One dm_control episode of the ``track`` task driven by the controller of ``my_controller.py``.

    python examples/episode.py [--time-limit 0.5] [--seed 0]

Prints the return, the mean reward per step (in [0, 1]) and the jaw-face tracking error.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from cooparm_mj import suite
from cooparm_mj.suite.policies import make_policy, run_episode

HERE = Path(__file__).resolve().parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--time-limit", type=float, default=0.5, help="episode length, s")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    env = suite.load("track", preset="paper", task_kwargs={"random": args.seed, "time_limit": args.time_limit})
    policy = make_policy(f"{HERE / 'my_controller.py'}:make", env)
    stats = run_episode(env, policy)
    print(
        f"track, {policy.name}: return {stats['return']:.1f} over {stats['steps']} steps, "
        f"mean reward {stats['mean_reward']:.3f}, rms error {1e3 * stats['rms_error']:.2f} mm, "
        f"max error {1e3 * stats['max_error']:.2f} mm"
    )


if __name__ == "__main__":
    main()
