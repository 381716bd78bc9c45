"""A Gymnasium vector environment whose worker processes each step several environments per message.

Gymnasium's ``AsyncVectorEnv`` and stable-baselines3's ``SubprocVecEnv`` run one environment per
process: every vector step costs each environment one round trip through a pipe. On a 2-core VM that
round trip (send, wake the worker, wake this process) takes about 0.5 ms against a 1.9 ms step of
``track`` at ``fast``, and two workers gave 1.02-1.40x the steps per second of one environment
(``docs/results/environment.md``). :class:`BatchedVectorEnv` splits ``num_envs`` environments over
``workers`` workers; each holds its share in a ``gymnasium.vector.SyncVectorEnv`` and steps
all of them for one message, so the round trip is paid once per worker per vector step, not once
per environment.

What a vector environment of the ids promises, it keeps:

- **The same episodes as ``SyncVectorEnv``** of the same environments: environment ``i`` is seeded
  ``seed + i`` by ``reset(seed=seed)`` (or ``seed[i]`` from a list), as Gymnasium's vector
  environments seed theirs, and observations, rewards, ``terminated``, ``truncated`` and infos are
  those a ``SyncVectorEnv`` of the same environments returns for the same actions (tested bit for
  bit, across an autoreset).
- **Autoreset** is each worker's ``SyncVectorEnv``'s: ``NEXT_STEP`` by default (Gymnasium's), or
  ``SAME_STEP`` / ``DISABLED`` by ``autoreset_mode``; ``metadata["autoreset_mode"]`` says which.
- **Infos** are merged as Gymnasium's vector environments merge them: for each key an array over
  all environments and a mask ``"_key"`` saying which of them set it.
- **Errors**: an exception in a worker (building, resetting or stepping its environments) is raised
  here as a ``RuntimeError`` that names the worker, its environments and the exception; a worker
  that dies is one too. Either closes the vector environment.

The registered ids are its ``vector_entry_point``::

    envs = gymnasium.make_vec("cooparm/track-fast-v0", num_envs=8, vectorization_mode="vector_entry_point",
                              workers=2, action_space="chord")

(keyword arguments other than ``workers``, ``context``, ``autoreset_mode``, ``spin_s`` and
``in_process`` are :func:`cooparm_mj.suite.gym_adapter.make`'s, for every environment).

``workers`` is how many processes step environments, this one included: by default
(``in_process=True``) this process steps the first block itself, between sending the other
workers their commands and reading their replies, so ``workers - 1`` processes are started and
none waits on a core this process needs (with ``in_process=False``, ``workers`` processes are
started and this one waits). ``workers`` defaults to ``min(num_envs, os.cpu_count())``;
``num_envs`` need not be a multiple of it (the first workers take one environment more). How many
environments per worker pay for their round trip is a property of the machine:
``scripts/bench_vector_env.py`` measures it (``--envs-per-worker``).

A worker that has replied polls its pipe for up to ``spin_s`` (default 10 ms) before it blocks
on it. A process that blocks lets its core idle, and on a virtual machine the steps that follow
an idle spell run slower: four environments stepped in one process took 0.87 ms of CPU per step
back to back and 1.11 ms with a 2 ms sleep between steps (2-core VM), and the workers of a vector
environment wait like that at every step (for the slower worker, for this process). Polling keeps
the core busy for that while; it costs the worker's CPU while it waits, so pass ``spin_s=0``
where a learner in this process needs the cores between steps (an off-policy update after each
step, say) and the steps are far apart.

Workers start with ``multiprocessing``'s default start method (``context=None``), as Gymnasium's
``AsyncVectorEnv`` starts its own: ``fork`` on Linux up to Python 3.13, so that a script without an
``if __name__ == "__main__":`` guard works. A process that renders (an OpenGL context) or runs
threads before it builds the vector environment should pass ``context="spawn"`` (or
``"forkserver"``), and then guard its script, as those start methods import it in each worker.
The environment constructors are sent with ``cloudpickle`` (Gymnasium's ``CloudpickleWrapper``),
so closures and lambdas work.
"""

from __future__ import annotations

import functools
import multiprocessing
import os
import time
import traceback
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium
import numpy as np
from gymnasium.vector import AutoresetMode, SyncVectorEnv, VectorEnv
from gymnasium.vector.utils import CloudpickleWrapper, batch_space

__all__ = ["BatchedVectorEnv", "make_vec"]

CONTEXTS = ("spawn", "forkserver", "fork")


def sync_handler(env_fns: list, autoreset_mode: str) -> tuple[Callable[[str, Any], Any], Any]:
    """A block's environments in a ``SyncVectorEnv``: ``handle(command, payload) -> reply`` and
    the first reply (the spaces, metadata and render mode)."""
    envs = SyncVectorEnv(env_fns, copy=False, autoreset_mode=AutoresetMode(autoreset_mode))

    def handle(command: str, payload: Any) -> Any:
        if command == "step":
            return envs.step(payload)
        if command == "reset":
            seeds, options = payload
            return envs.reset(seed=seeds, options=options)
        if command == "call":
            name, args, kwargs = payload
            return envs.call(name, *args, **kwargs)
        if command == "get_attr":
            return envs.get_attr(payload)
        if command == "set_attr":
            name, values = payload
            return envs.set_attr(name, values)
        if command == "close":
            return envs.close()
        raise ValueError(f"unknown command {command!r}")

    return handle, (envs.single_observation_space, envs.single_action_space, envs.metadata, envs.render_mode)


def _error(exc: BaseException) -> tuple[str, tuple[str, str]]:
    return "error", (f"{type(exc).__name__}: {exc}", traceback.format_exc())


def _serve(conn, env_fns: CloudpickleWrapper, factory: Callable, args: tuple, spin: float) -> None:
    """A worker process: ``factory(env_fns, *args)``'s handler, one reply per command."""
    handle = None
    try:
        handle, first = factory(env_fns.fn, *args)
        conn.send(("ok", first))
        while True:
            command, payload = receive(conn, spin)
            value = handle(command, payload)
            if command == "close":
                handle = None
                conn.send(("ok", None))
                return
            conn.send(("ok", value))
    except (KeyboardInterrupt, EOFError):
        pass  # the parent is gone or interrupted: nothing to reply to
    except BaseException as exc:  # noqa: BLE001 - reported to the parent, which raises it
        try:
            conn.send(_error(exc))
        except (BrokenPipeError, OSError):
            pass
    finally:
        if handle is not None:
            try:
                handle("close", None)
            except Exception:  # noqa: BLE001 - closing after an error: the error is what matters
                pass
        conn.close()


class _InProcess:
    """This process as a worker: a pipe's ``send``/``recv``/``poll`` over a handler, so that
    :class:`WorkerPool` treats it as the others. ``send`` keeps the command, ``recv`` runs it;
    the pool sends to every worker before it receives, so this block is stepped while the worker
    processes step theirs."""

    def __init__(self, env_fns: list, factory: Callable, args: tuple) -> None:
        self._handle, self._next = None, None
        try:
            self._handle, first = factory(env_fns, *args)
            self._reply = ("ok", first)
        except Exception as exc:  # noqa: BLE001 - raised by the pool, as a worker's would be
            self._reply = _error(exc)

    def send(self, message: tuple[str, Any]) -> None:
        self._next = message

    def poll(self, timeout: float | None = None) -> bool:
        return True

    def recv(self) -> tuple[str, Any]:
        if self._reply is not None:
            reply, self._reply = self._reply, None
            return reply
        if self._handle is None:
            raise EOFError
        (command, payload), self._next = self._next, None
        try:
            value = self._handle(command, payload)
        except Exception as exc:  # noqa: BLE001 - raised by the pool, as a worker's would be
            return _error(exc)
        if command == "close":
            self._handle = None
        return "ok", value

    def close(self) -> None:
        if self._handle is not None:
            handle, self._handle = self._handle, None
            handle("close", None)


SPIN_S = 0.01  # s a worker polls for its next command before it blocks (module docstring)


def receive(conn, spin: float):
    """The next message on ``conn``, polled for up to ``spin`` s before a blocking read."""
    if spin > 0 and not conn.poll():
        deadline = time.perf_counter() + spin
        while not conn.poll():
            if time.perf_counter() > deadline:
                break
    return conn.recv()


def _split(n: int, workers: int) -> list[range]:
    """``n`` environment indices in ``workers`` consecutive blocks, the first ones a step larger."""
    size, extra = divmod(n, workers)
    out, lo = [], 0
    for w in range(workers):
        hi = lo + size + (1 if w < extra else 0)
        out.append(range(lo, hi))
        lo = hi
    return out


def _take(batch: Any, block: range) -> Any:
    """Rows ``block`` of a batched action (an array, or a dict of them)."""
    if isinstance(batch, dict):
        return {k: _take(v, block) for k, v in batch.items()}
    return batch[block.start : block.stop]


def _cat(parts: list[Any]) -> Any:
    """Batched observations of consecutive blocks as one batch (arrays, or dicts of them)."""
    if isinstance(parts[0], dict):
        return {k: _cat([p[k] for p in parts]) for k in parts[0]}
    return np.concatenate(parts, axis=0)


def _merge_infos(parts: list[dict[str, Any]], blocks: list[range], n: int) -> dict[str, Any]:
    """Vector infos of consecutive blocks (Gymnasium's form: ``key`` an array over the block and
    ``"_key"`` its mask; nested dicts alike) as the infos of all ``n`` environments; a key a block
    does not set is zero there (``None`` for objects) and masked out."""
    return _or_merge([_widen(part, block, n) for part, block in zip(parts, blocks, strict=True)])


def _widen(info: dict[str, Any], block: range, n: int) -> dict[str, Any]:
    """A block's vector infos over all ``n`` environments: its rows in place, the others masked out."""
    out: dict[str, Any] = {}
    for key, value in info.items():
        if key.startswith("_"):
            continue
        mask = np.zeros(n, dtype=bool)
        given = info.get("_" + key)
        mask[block.start : block.stop] = True if given is None else given
        if isinstance(value, dict):
            out[key] = _widen(value, block, n)
        else:
            rows = np.asarray(value)
            if rows.dtype == object:
                wide = np.full(n, None, dtype=object)
            else:
                wide = np.zeros((n,) + rows.shape[1:], rows.dtype)
            wide[block.start : block.stop] = rows
            out[key] = wide
        out["_" + key] = mask
    return out


def _or_merge(wide: list[dict[str, Any]]) -> dict[str, Any]:
    """Infos over all environments whose masks are disjoint, as one."""
    out: dict[str, Any] = {}
    for info in wide:
        for key, value in info.items():
            if key.startswith("_"):
                continue
            mask = info["_" + key]
            if key not in out:
                out[key], out["_" + key] = value, mask.copy()
                continue
            if isinstance(value, dict):
                out[key] = _or_merge([out[key], value])
            else:
                merged = out[key]
                if merged.dtype != value.dtype:
                    common = object if object in (merged.dtype, value.dtype) else np.result_type(merged, value)
                    merged = merged.astype(common)
                merged[mask] = value[mask]
                out[key] = merged
            out["_" + key] = out["_" + key] | mask
    return out


def check_workers(n: int, workers: int | None, context: str | None, spin_s: float) -> int:
    """``workers`` for ``n`` environments (default ``min(n, os.cpu_count())``), checked with
    ``context`` and ``spin_s``; one-line ``ValueError`` otherwise."""
    if n < 1:
        raise ValueError("env_fns = []: expected at least one environment constructor")
    if workers is None:
        workers = min(n, os.cpu_count() or 1)
    if not (isinstance(workers, int) and not isinstance(workers, bool) and 1 <= workers <= n):
        raise ValueError(f"workers = {workers!r}: expected an integer from 1 to num_envs = {n}")
    if context is not None and context not in CONTEXTS:
        raise ValueError(f"context = {context!r}: expected None (the platform's default) or one of {list(CONTEXTS)}")
    if not (isinstance(spin_s, (int, float)) and not isinstance(spin_s, bool) and 0.0 <= spin_s < 1.0):
        raise ValueError(f"spin_s = {spin_s!r}: expected seconds in [0, 1)")
    return workers


class WorkerPool:
    """Workers each holding a block of consecutive environments through ``factory(env_fns, *args)``
    (:func:`sync_handler` or the stable-baselines3 adapter's): a first reply when its environments
    are built, then one reply per command, ``("ok", value)`` or ``("error", (one line,
    traceback))``. Each worker is a process that polls for ``spin`` s before it blocks, except,
    with ``in_process``, the first, which is this process (:class:`_InProcess`). The plumbing of
    :class:`BatchedVectorEnv` and of :mod:`cooparm_mj.suite.sb3`."""

    def __init__(
        self,
        env_fns: list,
        workers: int,
        context: str | None,
        factory: Callable,
        args: tuple = (),
        *,
        spin: float = 0.0,
        in_process: bool = True,
    ) -> None:
        self.blocks = _split(len(env_fns), workers)
        self.closed = False
        self._conns: list[Any] = []
        self._procs: list[multiprocessing.process.BaseProcess | None] = []
        ctx = multiprocessing.get_context(context)
        blocks_fns = [[env_fns[i] for i in block] for block in self.blocks]
        for w, fns in enumerate(blocks_fns):
            if in_process and w == 0:
                self._conns.append(None)  # built after the processes start, so that they build theirs meanwhile
                self._procs.append(None)
                continue
            parent, child = ctx.Pipe()
            proc = ctx.Process(target=_serve, args=(child, CloudpickleWrapper(fns), factory, args, spin), daemon=True)
            proc.start()
            child.close()
            self._conns.append(parent)
            self._procs.append(proc)
        if in_process:
            self._conns[0] = _InProcess(blocks_fns[0], factory, args)
        self.first = self.gather("start")  # each worker's first reply

    def command(self, what: str, messages: list[tuple[str, Any]]) -> list[Any]:
        """Send each worker its message, then gather the replies (:meth:`gather`)."""
        if self.closed:
            raise RuntimeError(f"{what}: the vector environment is closed")
        sent = []
        for conn, message in zip(self._conns, messages, strict=True):
            try:
                conn.send(message)
                sent.append(True)
            except (BrokenPipeError, OSError):
                sent.append(False)
        return self.gather(what, sent)

    def gather(self, what: str, sent: list[bool] | None = None) -> list[Any]:
        """One reply from each worker (of those ``sent`` a message); a worker's error, or its
        death, closes the pool and is raised as one ``RuntimeError`` naming the worker and its
        environments (the traceback in the error's notes)."""
        if self.closed:
            raise RuntimeError(f"{what}: the vector environment is closed")
        replies, failure = [], None
        for w, conn in enumerate(self._conns):
            try:
                if sent is not None and not sent[w]:
                    raise EOFError
                status, value = conn.recv()
            except (EOFError, OSError):
                proc = self._procs[w]
                if proc is not None:
                    proc.join(timeout=5.0)
                code = "closed" if proc is None else f"exit code {proc.exitcode}"
                status, value = "error", (f"the worker process died ({code})", "")
            if status == "error" and failure is None:
                block = self.blocks[w]
                where = "this process, " if self._procs[w] is None else ""
                failure = (
                    f"{what}: worker {w} ({where}environments {block.start}-{block.stop - 1}): {value[0]}",
                    value[1],
                )
            replies.append(value)
        if failure is not None:
            self.close()
            err = RuntimeError(failure[0])
            if failure[1]:
                err.add_note(failure[1].rstrip())
            raise err
        return replies

    def close(self) -> None:
        """Close the workers' environments and end the workers (idempotent)."""
        if self.closed:
            return
        self.closed = True
        for conn in self._conns:
            try:
                conn.send(("close", None))
            except (BrokenPipeError, OSError):
                pass
        for conn in self._conns:
            try:
                if conn.poll(10.0):
                    conn.recv()
            except (EOFError, OSError):
                pass
            conn.close()
        for proc in self._procs:
            if proc is None:
                continue
            proc.join(timeout=10.0)
            if proc.is_alive():
                proc.terminate()
                proc.join()


class BatchedVectorEnv(VectorEnv):
    """``len(env_fns)`` environments stepped by ``workers`` workers (this process among them by
    default), each stepping its share of them per message (module docstring).

    Args:
        env_fns: one constructor per environment (each returns a ``gymnasium.Env``; they are sent
            to the worker processes with cloudpickle).
        workers: how many processes step environments (this one included with ``in_process``), at
            most ``len(env_fns)``; default ``min(len(env_fns), os.cpu_count())``.
        context: the ``multiprocessing`` start method: ``None`` (the platform's default), ``spawn``,
            ``forkserver`` or ``fork``.
        autoreset_mode: each worker's ``SyncVectorEnv`` autoreset (``AutoresetMode`` or its value).
        spin_s: how long a worker polls for its next command before it blocks (s; 0: block at once).
        in_process: this process is the first worker: it steps the first block between sending
            the others their commands and reading their replies, and ``workers - 1`` processes
            are started (default); ``False`` starts ``workers`` processes.
    """

    def __init__(
        self,
        env_fns: Sequence[Callable[[], gymnasium.Env]],
        *,
        workers: int | None = None,
        context: str | None = None,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        spin_s: float = SPIN_S,
        in_process: bool = True,
    ) -> None:
        env_fns = list(env_fns)
        n = len(env_fns)
        self.closed = True  # until the workers run
        workers = check_workers(n, workers, context, spin_s)
        try:
            mode = autoreset_mode if isinstance(autoreset_mode, AutoresetMode) else AutoresetMode(autoreset_mode)
        except ValueError:
            modes = [m.value for m in AutoresetMode]
            raise ValueError(f"autoreset_mode = {autoreset_mode!r}: expected one of {modes}") from None
        self.num_envs = n
        self.workers = workers
        self._pool = WorkerPool(
            env_fns, workers, context, sync_handler, (mode.value,), spin=float(spin_s), in_process=bool(in_process)
        )
        self.closed = False
        self.blocks = self._pool.blocks
        obs_space, act_space, metadata, render_mode = self._pool.first[0]
        self.single_observation_space = obs_space
        self.single_action_space = act_space
        self.observation_space = batch_space(obs_space, n)
        self.action_space = batch_space(act_space, n)
        self.metadata = dict(metadata)
        self.metadata["autoreset_mode"] = mode
        self.render_mode = render_mode

    # -- the vector API ------------------------------------------------------------------------

    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None):
        """Reset every environment; ``seed`` an int (environment ``i`` gets ``seed + i``), a list
        of one seed (or ``None``) per environment, or ``None``."""
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed has {len(seeds)} entries: expected one per environment, {self.num_envs}")
        replies = self._command("reset", [("reset", ([seeds[i] for i in block], options)) for block in self.blocks])
        return _cat([r[0] for r in replies]), _merge_infos([r[1] for r in replies], self.blocks, self.num_envs)

    def step(self, actions):
        """Step every environment by its row of ``actions`` (``num_envs`` rows of the single
        action space's shape)."""
        batch = actions if isinstance(actions, dict) else np.asarray(actions)
        rows = len(next(iter(batch.values()))) if isinstance(batch, dict) else (batch.shape[0] if batch.ndim else 0)
        if rows != self.num_envs:
            shape = getattr(batch, "shape", None)
            raise ValueError(
                f"actions of shape {shape}: expected {self.num_envs} rows, one per environment, "
                f"each of the single action space {self.single_action_space}"
            )
        replies = self._command("step", [("step", _take(batch, block)) for block in self.blocks])
        obs = _cat([r[0] for r in replies])
        reward = np.concatenate([r[1] for r in replies]).astype(np.float64, copy=False)
        terminated = np.concatenate([r[2] for r in replies]).astype(bool, copy=False)
        truncated = np.concatenate([r[3] for r in replies]).astype(bool, copy=False)
        return obs, reward, terminated, truncated, _merge_infos([r[4] for r in replies], self.blocks, self.num_envs)

    def render(self) -> tuple[Any, ...] | None:
        """Each environment's ``render()``, in order (``None`` without a render mode)."""
        if self.render_mode is None:
            return None
        return self.call("render")

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """``getattr(env, name)(*args, **kwargs)`` of every environment (the attribute itself where it
        is not callable), in order."""
        replies = self._command("call", [("call", (name, args, kwargs))] * self.workers)
        return tuple(x for reply in replies for x in reply)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """The attribute ``name`` of every environment, in order."""
        replies = self._command("get_attr", [("get_attr", name)] * self.workers)
        return tuple(x for reply in replies for x in reply)

    def set_attr(self, name: str, values: Any) -> None:
        """Set ``name`` on every environment: one value for all, or a list of one per environment."""
        if isinstance(values, (list, tuple)):
            if len(values) != self.num_envs:
                raise ValueError(f"values has {len(values)} entries: expected one per environment, {self.num_envs}")
            per = [[values[i] for i in block] for block in self.blocks]
        else:
            per = [[values] * len(block) for block in self.blocks]
        self._command("set_attr", [("set_attr", (name, vals)) for vals in per])

    def close_extras(self, **kwargs: Any) -> None:
        """Close the workers' environments and end the workers (``close()``; idempotent)."""
        if hasattr(self, "_pool"):
            self._pool.close()

    def _command(self, what: str, messages: list[tuple[str, Any]]) -> list[Any]:
        """:meth:`WorkerPool.command`; an error closes this vector environment too."""
        if self.closed:
            raise RuntimeError(f"{what}: the vector environment is closed")
        try:
            return self._pool.command(what, messages)
        except RuntimeError:
            self.close()
            raise


def make_vec(
    num_envs: int = 1,
    *,
    task: str,
    preset: str = "fast",
    workers: int | None = None,
    context: str | None = None,
    autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
    spin_s: float = SPIN_S,
    in_process: bool = True,
    **kwargs: Any,
) -> BatchedVectorEnv:
    """``num_envs`` environments of ``task`` on ``preset`` in a :class:`BatchedVectorEnv` (the
    registered ids' ``vector_entry_point``); ``kwargs`` are
    :func:`cooparm_mj.suite.gym_adapter.make`'s, the same for every environment."""
    from cooparm_mj.suite.gym_adapter import make

    if not (isinstance(num_envs, int) and not isinstance(num_envs, bool) and num_envs >= 1):
        raise ValueError(f"num_envs = {num_envs!r}: expected a positive integer")
    fn = functools.partial(make, task, preset=preset, **kwargs)
    return BatchedVectorEnv(
        [fn] * num_envs, workers=workers, context=context, autoreset_mode=autoreset_mode, spin_s=spin_s,
        in_process=in_process,
    )  # fmt: skip
