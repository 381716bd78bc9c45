"""stable-baselines3's vector-environment API over worker processes that each step several
environments per message (extra ``learn``).

stable-baselines3's ``SubprocVecEnv`` runs one environment per process and pays a pipe round trip
per environment step, as Gymnasium's ``AsyncVectorEnv`` does (:mod:`cooparm_mj.suite.vector`).
:class:`BatchedSubprocVecEnv` is a ``stable_baselines3.common.vec_env.VecEnv`` whose workers
(:class:`cooparm_mj.suite.vector.WorkerPool`) each hold a block of the environments and step them
all for one message. It takes what ``SubprocVecEnv`` takes, so stable-baselines3's own helper builds
it::

    from stable_baselines3.common.env_util import make_vec_env
    from cooparm_mj.suite.sb3 import BatchedSubprocVecEnv

    venv = make_vec_env("cooparm_mj:cooparm/track-fast-v0", n_envs=8, seed=0,
                        vec_env_cls=BatchedSubprocVecEnv, vec_env_kwargs={"workers": 2},
                        env_kwargs={"action_space": "chord"})

and it returns what ``SubprocVecEnv`` returns for the same environments, seeds and actions
(tested bit for bit): ``done`` is ``terminated or truncated``, an ended episode is reset in the
same step with its last observation in ``info["terminal_observation"]``, ``info["TimeLimit.truncated"]``
marks a time limit, ``reset_infos`` holds the infos of the latest resets, and seeds (``seed()``)
and options (``set_options``) apply to the next ``reset()`` only. ``get_attr``, ``set_attr``,
``env_method`` and ``env_is_wrapped`` reach the environments of ``indices`` only. ``workers``
defaults to ``min(n_envs, os.cpu_count())``; ``start_method`` is ``SubprocVecEnv``'s keyword (default:
the platform's, as :class:`cooparm_mj.suite.vector.BatchedVectorEnv`'s); ``spin_s`` is
:class:`~cooparm_mj.suite.vector.BatchedVectorEnv`'s, and so is ``in_process``.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium
import numpy as np
from stable_baselines3.common.env_util import is_wrapped
from stable_baselines3.common.vec_env import VecEnv

from cooparm_mj.suite.vector import SPIN_S, WorkerPool, check_workers

__all__ = ["BatchedSubprocVecEnv"]


def _stack(parts: list[Any]) -> Any:
    """Observations of one environment each, stacked (arrays, or dicts of them)."""
    if isinstance(parts[0], dict):
        return {k: _stack([p[k] for p in parts]) for k in parts[0]}
    return np.stack(parts)


def sb3_handler(env_fns: list) -> tuple[Any, Any]:
    """A block's environments as stable-baselines3's ``SubprocVecEnv`` worker runs one: the
    handler (:class:`cooparm_mj.suite.vector.WorkerPool`) and the first reply (the spaces and the
    render mode)."""
    envs = [fn() for fn in env_fns]

    def handle(command: str, payload: Any) -> Any:
        if command == "step":
            out = []
            for env, action in zip(envs, payload, strict=True):
                obs, reward, terminated, truncated, info = env.step(action)
                done = terminated or truncated
                info["TimeLimit.truncated"] = truncated and not terminated
                reset_info = None
                if done:
                    info["terminal_observation"] = obs
                    obs, reset_info = env.reset()
                out.append((obs, reward, done, info, reset_info))
            return out
        if command == "reset":
            return [
                env.reset(seed=seed, **({"options": options} if options else {}))
                for env, (seed, options) in zip(envs, payload, strict=True)
            ]
        if command == "apply":  # (local indices, what, args) on those environments
            local, what, args = payload
            return [_apply(envs[i], what, args) for i in local]
        if command == "close":
            for env in envs:
                env.close()
            return None
        raise ValueError(f"unknown command {command!r}")

    first = envs[0]
    return handle, (first.observation_space, first.action_space, first.render_mode)


def _apply(env: gymnasium.Env, what: str, args: tuple) -> Any:
    """``SubprocVecEnv``'s worker commands on one environment."""
    if what == "get_attr":
        return env.get_wrapper_attr(args[0])
    if what == "has_attr":
        try:
            env.get_wrapper_attr(args[0])
            return True
        except AttributeError:
            return False
    if what == "set_attr":
        return setattr(env, args[0], args[1])
    if what == "env_method":
        name, method_args, method_kwargs = args
        return env.get_wrapper_attr(name)(*method_args, **method_kwargs)
    if what == "is_wrapped":
        return is_wrapped(env, args[0])
    if what == "render":
        return env.render()
    raise ValueError(f"unknown request {what!r}")


class BatchedSubprocVecEnv(VecEnv):
    """``len(env_fns)`` environments on ``workers`` workers (this process among them by default),
    stepped a block per message, with stable-baselines3's ``VecEnv`` API (module docstring)."""

    def __init__(
        self,
        env_fns: Sequence[Callable[[], gymnasium.Env]],
        start_method: str | None = None,
        *,
        workers: int | None = None,
        spin_s: float = SPIN_S,
        in_process: bool = True,
    ) -> None:
        env_fns = list(env_fns)
        self.closed = True  # until the workers run
        self.waiting = False
        workers = check_workers(len(env_fns), workers, start_method, spin_s)
        self._pool = WorkerPool(
            env_fns, workers, start_method, sb3_handler, spin=float(spin_s), in_process=bool(in_process)
        )
        self.closed = False
        self.workers = workers
        self.blocks = self._pool.blocks
        observation_space, action_space, render_mode = self._pool.first[0]
        super().__init__(len(env_fns), observation_space, action_space)
        self.render_mode = render_mode
        self._actions: np.ndarray | None = None
        # what the next reset() passes each environment (seed(), set_options()); kept here rather
        # than in the base class's private fields
        self._next_seeds: list[int | None] = [None] * self.num_envs
        self._next_options: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]

    def seed(self, seed: int | None = None) -> list[int]:
        """Seeds ``seed + i`` for the next :meth:`reset` (a random ``seed`` when ``None``), as
        stable-baselines3's vector environments draw them."""
        if seed is None:
            seed = int(np.random.randint(0, np.iinfo(np.uint32).max, dtype=np.uint32))
        self._next_seeds = [seed + i for i in range(self.num_envs)]
        return list(self._next_seeds)

    def set_options(self, options: list[dict] | dict | None = None) -> None:
        """Options for the next :meth:`reset`: one dict for all, or one per environment."""
        options = {} if options is None else options
        per = [options] * self.num_envs if isinstance(options, dict) else list(options)
        self._next_options = copy.deepcopy(per)

    def reset(self):
        payload = [("reset", [(self._next_seeds[i], self._next_options[i]) for i in block]) for block in self.blocks]
        pairs = [pair for reply in self._command("reset", payload) for pair in reply]
        self.reset_infos = [info for _, info in pairs]
        self._next_seeds = [None] * self.num_envs  # seeds and options are used once
        self._next_options = [{} for _ in range(self.num_envs)]
        return _stack([obs for obs, _ in pairs])

    def step_async(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions) if not isinstance(actions, dict) else actions
        rows = len(next(iter(actions.values()))) if isinstance(actions, dict) else len(actions)
        if rows != self.num_envs:
            raise ValueError(f"actions of {rows} rows: expected {self.num_envs}, one per environment")
        self._actions = actions
        self.waiting = True

    def step_wait(self):
        actions, self._actions = self._actions, None
        self.waiting = False
        if actions is None:
            raise RuntimeError("step_wait() without step_async(actions)")
        if isinstance(actions, dict):
            payload = [("step", [{k: v[i] for k, v in actions.items()} for i in block]) for block in self.blocks]
        else:
            payload = [("step", list(actions[block.start : block.stop])) for block in self.blocks]
        out = [row for reply in self._command("step", payload) for row in reply]
        for i, row in enumerate(out):
            if row[4] is not None:
                self.reset_infos[i] = row[4]
        obs = _stack([row[0] for row in out])
        rewards = np.array([row[1] for row in out])
        dones = np.array([row[2] for row in out])
        return obs, rewards, dones, [row[3] for row in out]

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            self._pool.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        if self.render_mode != "rgb_array":
            return [None] * self.num_envs
        return self._apply("render", (), None)

    def has_attr(self, attr_name: str) -> bool:
        return all(self._apply("has_attr", (attr_name,), None))

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return self._apply("get_attr", (attr_name,), indices)

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        self._apply("set_attr", (attr_name, value), indices)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        return self._apply("env_method", (method_name, method_args, method_kwargs), indices)

    def env_is_wrapped(self, wrapper_class: type[gymnasium.Wrapper], indices=None) -> list[bool]:
        return self._apply("is_wrapped", (wrapper_class,), indices)

    def _apply(self, what: str, args: tuple, indices) -> list[Any]:
        """``what`` on the environments of ``indices`` (stable-baselines3's forms), in their order."""
        if indices is None:
            indices = range(self.num_envs)
        elif isinstance(indices, (int, np.integer)):
            indices = [indices]
        wanted = [int(i) for i in indices]
        for i in wanted:
            if not 0 <= i < self.num_envs:
                raise IndexError(f"indices holds {i}: expected environment indices from 0 to {self.num_envs - 1}")
        payload = [("apply", ([i - block.start for i in wanted if i in block], what, args)) for block in self.blocks]
        replies = self._command(what, payload)
        by_index: dict[int, Any] = {}
        for block, reply in zip(self.blocks, replies, strict=True):
            by_index.update(zip([i for i in wanted if i in block], reply, strict=True))
        return [by_index[i] for i in wanted]

    def _command(self, what: str, messages: list) -> list[Any]:
        """:meth:`WorkerPool.command`; an error closes this vector environment too."""
        if self.closed:
            raise RuntimeError(f"{what}: the vector environment is closed")
        try:
            return self._pool.command(what, messages)
        except RuntimeError:
            self.closed = True
            raise
