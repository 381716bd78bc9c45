"""Train a small PPO agent (stable-baselines3) on the `track` task at the `fast` preset and plot its
return against the project's controllers.

    .venv/bin/pip install 'cooparm[rl,learn]'     # gymnasium + shimmy, stable-baselines3 (+ torch)
    .venv/bin/python examples/train_ppo.py        # 150k agent steps, a few minutes of CPU
    .venv/bin/python examples/train_ppo.py --quick --out /tmp/ppo   # a smoke run (what CI does)

The agent sees the flattened observation of :func:`cooparm_mj.suite.gym_adapter.make` (41 numbers)
and acts every 20 ms (the preset's control step) with the six torques over their limits. Every
``--eval-every`` agent steps it is scored deterministically on the same ``--eval-episodes`` seeded
episodes, by the project's score: return per step of the full 2 s episode (an episode that loses the
beam earns 0 for the steps it did not reach). The controllers are scored on the same seeds: ``zero``
at 20 ms like the agent, ``pd`` and ``smc-sat`` at 1 ms, the rate they are designed for (at 20 ms
they saturate and lose the beam). Writes ``learning_curve.png`` and ``learning_curve.json`` into
``--out`` (default ``docs/figures``).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from cooparm_mj.suite import policies
from cooparm_mj.suite.gym_adapter import make

TASK, PRESET = "track", "fast"


def score(model, episodes: int, seed: int) -> float:
    """Mean return per step of the agent's deterministic policy over ``episodes`` seeded episodes."""
    env = make(TASK, preset=PRESET)
    n_steps = env.unwrapped.dm_env.task.n_steps
    total = 0.0
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(action)
            total += reward
            done = terminated or truncated
    env.close()
    return total / (episodes * n_steps)


def controller_scores(episodes: int, seed: int) -> dict[str, float]:
    out = {}
    for name, kwargs in (("zero", {}), ("pd", {"control_timestep": 1e-3}), ("smc-sat", {"control_timestep": 1e-3})):
        runs = []
        for k in range(episodes):  # the same seeds as the agent's evaluation episodes
            r = policies.evaluate(TASK, name, preset=PRESET, episodes=1, seed=seed + k, task_kwargs=kwargs)
            runs.append(r["mean_reward"])
        out[name] = float(np.mean(runs))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timesteps", type=int, default=150_000, help="agent steps to train")
    ap.add_argument("--eval-every", type=int, default=10_000)
    ap.add_argument("--eval-episodes", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("docs/figures"))
    ap.add_argument("--quick", action="store_true", help="2048 steps, 1 evaluation episode (smoke test)")
    args = ap.parse_args(argv)
    if args.quick:
        args.timesteps, args.eval_every, args.eval_episodes = 2048, 1024, 1

    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback

    torch.set_num_threads(1)  # a small MLP: threads only contend with the simulation
    eval_seed = 10_000 + args.seed  # evaluation seeds apart from the training stream
    curve: list[tuple[int, float, float]] = []
    t0 = time.perf_counter()

    class Evaluate(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % args.eval_every == 0:
                curve.append(
                    (self.num_timesteps, score(self.model, args.eval_episodes, eval_seed), time.perf_counter() - t0)
                )
                print(
                    f"{curve[-1][0]:>8} steps  return per step {curve[-1][1]:.3f}  ({curve[-1][2]:.0f} s)", flush=True
                )
            return True

    env = make(TASK, preset=PRESET, task_kwargs={"random": args.seed})
    model = PPO("MlpPolicy", env, n_steps=1024, batch_size=256, learning_rate=3e-4, gamma=0.98,
                seed=args.seed, device="cpu", verbose=0)  # fmt: skip
    curve.append((0, score(model, args.eval_episodes, eval_seed), 0.0))
    model.learn(total_timesteps=args.timesteps, callback=Evaluate())
    train_s = time.perf_counter() - t0
    ctrl = controller_scores(args.eval_episodes, eval_seed)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    args.out.mkdir(parents=True, exist_ok=True)
    steps, returns, _ = zip(*curve, strict=True)
    fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    ax.plot(steps, returns, "o-", color="C0", label="PPO (stable-baselines3), 20 ms steps")
    styles = {"zero": ("0.4", ":"), "pd": ("C2", "--"), "smc-sat": ("C3", "-.")}
    for name, value in ctrl.items():
        rate = "20 ms" if name == "zero" else "1 ms"
        color, ls = styles[name]
        ax.axhline(value, color=color, ls=ls, label=f"{name} ({rate} steps): {value:.3f}")
    ax.set_xlabel("agent steps (20 ms each)")
    ax.set_ylabel("return per step [-]")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(
        f"{TASK} at the {PRESET} preset, {args.eval_episodes} evaluation episodes, {train_s / 60:.1f} min of training"
    )
    ax.legend(loc="center right", fontsize=8)
    fig.savefig(args.out / "learning_curve.png", dpi=120)
    (args.out / "learning_curve.json").write_text(json.dumps(
        {"curve": [{"steps": s, "return_per_step": r, "wall_s": w} for s, r, w in curve], "controllers": ctrl,
         "train_wall_s": train_s, "timesteps": args.timesteps, "seed": args.seed}, indent=1))  # fmt: skip
    print(f"controllers: {ctrl}; wrote {args.out}/learning_curve.png, learning_curve.json")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
