"""Train an agent (stable-baselines3's SAC or PPO) on a cooparm task with a chosen action space, and
score it on held-out seeded episodes against the project's controllers on the same seeds.

    .venv/bin/pip install 'cooparm[rl,learn]'
    # the track baseline: absolute beam-pose targets, 20 ms agent steps, at most 28 min of wall time
    .venv/bin/python examples/train_rl.py --task track --action-space chord --wall-limit 1680 --out runs/track-chord
    # residual on smc-sat: the controller at 1 kHz, the agent every 20 ms (action repeat 20)
    .venv/bin/python examples/train_rl.py --task hold --action-space residual --residual-base smc-sat \\
        --control-timestep 1e-3 --action-repeat 20 --wall-limit 1500 --out runs/hold-residual
    .venv/bin/python examples/train_rl.py --quick --out /tmp/rl   # a smoke run (a few hundred steps)

Training episodes are seeded from ``--seed``; every ``--eval-every`` agent steps the deterministic
policy is scored on ``--eval-episodes`` held-out episodes (seeds ``10000 + k``, never trained on) by
the project's score, the return per step of the full episode (an episode that loses the beam earns 0
for the steps it did not reach). After training (stopped at ``--timesteps`` or ``--wall-limit`` s,
whichever comes first) the last policy and the policy of the best evaluation (chosen on the
evaluation seeds) are scored on ``--final-episodes`` other held-out episodes (seeds ``20000 + k``),
with the same episodes under the zero action of the space (``--action-space chord``: the nominal
pose at rest; ``residual``: the controller alone) and under the controllers at 1 ms.
Observations are normalised by running statistics (stable-baselines3's ``VecNormalize``), frozen
for evaluation. Writes ``curve.json`` (curve, scores, wall time, steps, versions) and ``curve.png``.
"""

from __future__ import annotations

import argparse
import copy
import json
import platform
import subprocess
import time
from pathlib import Path

import numpy as np

from cooparm_mj.suite import policies
from cooparm_mj.suite.gym_adapter import make

EVAL_SEED, FINAL_SEED = 10_000, 20_000


def env_kwargs(args) -> dict:
    task_kwargs = {"action_space": args.action_space}
    if args.residual_base:
        task_kwargs["residual_base"] = args.residual_base
        task_kwargs["residual_scale"] = args.residual_scale
    if args.control_timestep:
        task_kwargs["control_timestep"] = args.control_timestep
    if args.time_limit:
        task_kwargs["time_limit"] = args.time_limit
    return {"preset": args.preset, "task_kwargs": task_kwargs, "action_repeat": args.action_repeat}


def score(act, args, seeds) -> list[float]:
    """Return per step of ``act(obs) -> action`` on each seeded episode (full-episode steps)."""
    env = make(args.task, **env_kwargs(args))
    n_steps = env.unwrapped.dm_env.task.n_steps
    out = []
    for s in seeds:
        obs, _ = env.reset(seed=int(s))
        total, done = 0.0, False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(act(obs))
            total += reward * args.action_repeat
            done = terminated or truncated
        out.append(total / n_steps)
    env.close()
    return out


def controller_scores(args, seeds) -> dict[str, list[float]]:
    """The controllers at the 1 ms they are designed for, each seed as its own one-episode run, on
    the raw torque space (their own)."""
    kwargs = {"control_timestep": 1e-3}
    if args.time_limit:
        kwargs["time_limit"] = args.time_limit
    out = {}
    for name in ("smc-sat", "pd"):
        out[name] = [
            policies.evaluate(args.task, name, preset=args.preset, episodes=1, seed=int(s), task_kwargs=kwargs)[
                "mean_reward"
            ]
            for s in seeds
        ]
    return out


def provenance() -> dict:
    import gymnasium
    import mujoco
    import stable_baselines3
    import torch

    import cooparm_mj

    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=False
        ).stdout.strip()
    except OSError:
        commit = ""
    return {
        "cooparm": getattr(cooparm_mj, "__version__", ""),
        "commit": commit,
        "mujoco": mujoco.__version__,
        "gymnasium": gymnasium.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "python": platform.python_version(),
        "cpus": __import__("os").cpu_count(),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="track", choices=("track", "carry", "hold"))
    ap.add_argument("--preset", default="fast")
    ap.add_argument("--action-space", default="chord")
    ap.add_argument("--residual-base", default=None, help="controller spec under --action-space residual")
    ap.add_argument("--residual-scale", type=float, default=0.1)
    ap.add_argument("--control-timestep", type=float, default=None, help="s (default: the preset's)")
    ap.add_argument("--action-repeat", type=int, default=1)
    ap.add_argument("--time-limit", type=float, default=None, help="s per episode (default: the task's)")
    ap.add_argument("--algo", default="sac", choices=("sac", "ppo"))
    ap.add_argument("--timesteps", type=int, default=1_000_000, help="agent steps at most")
    ap.add_argument("--wall-limit", type=float, default=1680.0, help="s of training wall time at most")
    ap.add_argument("--eval-every", type=int, default=5000)
    ap.add_argument("--eval-episodes", type=int, default=5)
    ap.add_argument("--final-episodes", type=int, default=20)
    ap.add_argument("--net", type=int, nargs="+", default=[64, 64], help="hidden layer sizes of actor and critic")
    ap.add_argument("--batch-size", type=int, default=128)
    ap.add_argument("--learning-rate", type=float, default=1e-3)
    ap.add_argument("--gamma", type=float, default=0.9, help="discount (the tracking reward is myopic)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("runs/rl"))
    ap.add_argument("--quick", action="store_true", help="300 steps, 1 episode per evaluation (smoke test)")
    args = ap.parse_args(argv)
    if args.quick:
        args.timesteps, args.eval_every, args.eval_episodes, args.final_episodes = 300, 150, 1, 1
        args.time_limit = args.time_limit or 0.4

    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    torch.set_num_threads(1)  # a small MLP: threads only contend with the simulation
    args.out.mkdir(parents=True, exist_ok=True)
    kwargs = env_kwargs(args)

    def make_train_env():
        env = make(args.task, **kwargs)
        env.reset(seed=args.seed)
        return env

    venv = VecNormalize(DummyVecEnv([make_train_env]), norm_obs=True, norm_reward=False, clip_obs=10.0)
    venv.seed(args.seed)
    if args.algo == "sac":
        model = SAC("MlpPolicy", venv, learning_rate=args.learning_rate, buffer_size=300_000, learning_starts=1000,
                    batch_size=args.batch_size, gamma=args.gamma, tau=0.005, train_freq=1, gradient_steps=1,
                    policy_kwargs={"net_arch": args.net}, seed=args.seed, device="cpu", verbose=0)  # fmt: skip
    else:
        model = PPO("MlpPolicy", venv, n_steps=2048, batch_size=args.batch_size,
                    learning_rate=args.learning_rate, gamma=args.gamma, policy_kwargs={"net_arch": args.net},
                    seed=args.seed, device="cpu", verbose=0)  # fmt: skip

    def act(obs):
        o = venv.normalize_obs(np.asarray(obs, dtype=np.float64)[None])
        return model.predict(o, deterministic=True)[0][0].astype(np.float64)

    best = {"score": -1.0, "steps": 0}  # the best evaluation's policy (validation seeds, not the final ones)

    started = provenance()  # the commit and versions the run starts from
    eval_seeds = EVAL_SEED + np.arange(args.eval_episodes)
    curve: list[dict] = []
    t0 = time.perf_counter()
    eval_s = [0.0]  # wall time spent in evaluations (inside the training wall time)

    def evaluate_now(steps: int) -> None:
        te = time.perf_counter()
        r = float(np.mean(score(act, args, eval_seeds)))
        eval_s[0] += time.perf_counter() - te
        curve.append({"steps": steps, "return_per_step": r, "wall_s": time.perf_counter() - t0})
        if r > best["score"]:
            best.update(score=r, steps=steps, obs_rms=copy.deepcopy(venv.obs_rms))
            model.policy.save(args.out / "best_policy.pt")
        print(f"{steps:>8} steps  held-out return per step {r:.3f}  ({curve[-1]['wall_s']:.0f} s)", flush=True)

    class Evaluate(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % args.eval_every == 0:
                evaluate_now(self.num_timesteps)
            return time.perf_counter() - t0 < args.wall_limit

    evaluate_now(0)
    model.learn(total_timesteps=args.timesteps, callback=Evaluate())
    train_s = time.perf_counter() - t0
    steps = int(model.num_timesteps)
    if curve[-1]["steps"] != steps:
        evaluate_now(steps)
    model.save(args.out / "model")
    venv.save(str(args.out / "vecnormalize.pkl"))

    final_seeds = FINAL_SEED + np.arange(args.final_episodes)
    agent = score(act, args, final_seeds)  # the last policy
    last_rms = venv.obs_rms
    model.policy.load_state_dict(type(model.policy).load(args.out / "best_policy.pt", device="cpu").state_dict())
    venv.obs_rms = best["obs_rms"]
    agent_best = score(act, args, final_seeds)  # the policy of the best evaluation
    venv.obs_rms = last_rms
    zero = score(lambda obs: np.zeros(6), args, final_seeds)
    ctrl = controller_scores(args, final_seeds) if args.action_space != "residual" or args.control_timestep else {}
    result = {
        "task": args.task, "preset": args.preset, "action_space": args.action_space,
        "residual_base": args.residual_base, "residual_scale": args.residual_scale,
        "control_timestep": args.control_timestep, "action_repeat": args.action_repeat, "algo": args.algo,
        "net": args.net, "batch_size": args.batch_size, "learning_rate": args.learning_rate, "gamma": args.gamma,
        "seed": args.seed, "agent_steps": steps, "train_wall_s": train_s, "eval_wall_s_inside": eval_s[0],
        "curve": curve, "final_seeds": final_seeds.tolist(),
        "best_eval": {"steps": best["steps"], "return_per_step": best["score"]},
        "final": {"agent": agent, "agent_best_eval": agent_best, "zero_action": zero, **ctrl},
        "final_mean": {"agent": float(np.mean(agent)), "agent_best_eval": float(np.mean(agent_best)),
                       "zero_action": float(np.mean(zero)),
                       **{k: float(np.mean(v)) for k, v in ctrl.items()}},
        "provenance": started,
    }  # fmt: skip
    (args.out / "curve.json").write_text(json.dumps(result, indent=1))
    print(f"trained {steps} agent steps in {train_s:.0f} s; held-out return per step: "
          + ", ".join(f"{k} {v:.3f}" for k, v in result["final_mean"].items()), flush=True)  # fmt: skip

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    ax.plot(
        [c["steps"] for c in curve],
        [c["return_per_step"] for c in curve],
        "o-",
        ms=3,
        label=f"{args.algo.upper()}, {args.action_space}",
    )
    for k, v in result["final_mean"].items():
        if not k.startswith("agent"):
            ax.axhline(
                v,
                ls="--",
                lw=1,
                color={"zero_action": "0.5", "smc-sat": "C3", "pd": "C2"}.get(k, "C4"),
                label=f"{k}: {v:.3f}",
            )
    ax.set_xlabel("agent steps")
    ax.set_ylabel("held-out return per step [-]")
    ax.set_title(f"{args.task} at {args.preset}, {args.action_space}: {train_s / 60:.1f} min, {steps} steps")
    ax.legend(fontsize=8)
    fig.savefig(args.out / "curve.png", dpi=110)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
