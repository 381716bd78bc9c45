"""cooparm's MuJoCo side, and the Python API of the project.

    import cooparm_mj as ca

    scenario = ca.load_scenario("paper").replace(duration=1.0)   # a name or a file, or ca.scenario_from_mapping
    run = ca.simulate(scenario, controller="smc-sat")             # or "my_pkg.laws:make", or a factory
    print(run.metrics["status"], run.metrics["rms_position_error_m"])
    run.save("runs/mine")                                         # metrics.json, timeseries.npz, figures

Every shipped TOML file is in :mod:`cooparm_mj.configs` (``plants/``: the presets, ``scenarios/``,
``experiments/``), found by discovery; :func:`register_preset` adds a preset of your own, and a plant
file goes wherever a preset name does.

Layers, bottom to top: :mod:`cooparm_mj.plant` (the MuJoCo plant, its accessors and the observer),
:mod:`cooparm_mj.closedloop` (scenarios, the loop, metrics, figures, Rerun recording),
:mod:`cooparm_mj.experiments` (verification, mismatch cases, judged runs, sweeps) and
:mod:`cooparm_mj.suite` (the dm_control environment), :mod:`cooparm_mj.bench`, :mod:`cooparm_mj.cli`.
The model side is the package ``controllers`` (no MuJoCo); controllers follow the contract of
:mod:`controllers.laws.contract` and are found through :mod:`controllers.laws.registry`.

The models here are small (6x6 solves, a few hundred degrees of freedom): BLAS threads only add
contention, and in a sweep with one process per core they oversubscribe it. Unless the user set
them, the thread counts are pinned to one before numpy is first imported.

Rendering (cameras, videos, ``physics.render()``) needs an OpenGL backend, which MuJoCo chooses from
``MUJOCO_GL`` when it is first imported. When ``MUJOCO_GL`` is unset and there is no display, a
headless one (``egl``, else ``osmesa``) is selected here if its library is installed; set
``MUJOCO_GL`` yourself to choose another; a value MuJoCo does not know is ignored with a warning
(MuJoCo would refuse to import).
"""

import ctypes.util as _ctypes_util
import os as _os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    _os.environ.setdefault(_var, "1")


# the values of MUJOCO_GL that MuJoCo documents (backends, and the switches that enable or disable rendering)
_MUJOCO_GL_VALUES = ("", "glfw", "egl", "osmesa", "glx", "cgl", "wgl", "disable", "disabled", "off", "false", "0",
                     "enable", "enabled", "on", "true", "1")  # fmt: skip


def _ignore_unknown_gl() -> None:
    """An unknown ``MUJOCO_GL`` makes MuJoCo's first import raise, which would break every command,
    ``--help`` included: it is dropped, with one warning line, and a backend is chosen as if unset."""
    value = _os.environ.get("MUJOCO_GL")
    if value is not None and value.lower().strip() not in _MUJOCO_GL_VALUES:
        import sys as _sys

        print(
            f"cooparm: warning: MUJOCO_GL={value!r} is not a MuJoCo rendering backend (egl, glfw, osmesa): ignored",
            file=_sys.stderr,
        )
        del _os.environ["MUJOCO_GL"]


def _select_headless_gl() -> None:
    if "MUJOCO_GL" in _os.environ or _os.environ.get("DISPLAY") or _os.environ.get("WAYLAND_DISPLAY"):
        return
    for backend, library in (("egl", "EGL"), ("osmesa", "OSMesa")):
        if _ctypes_util.find_library(library):
            _os.environ["MUJOCO_GL"] = backend
            return


_ignore_unknown_gl()
_select_headless_gl()

from controllers.errors import ConfigError, CooparmError  # noqa: E402
from controllers.laws import ControlContext, Controller, ControlOutput, Gains, Measurement, register  # noqa: E402
from cooparm_mj.closedloop.run import Run, run_scenario, simulate  # noqa: E402
from cooparm_mj.closedloop.scenario import Scenario, load_scenario, scenario_from_mapping, scenario_names  # noqa: E402
from cooparm_mj.plant.params import load_preset, preset_names, register_preset  # noqa: E402
from cooparm_mj.provenance import package_version as _package_version  # noqa: E402

__version__ = _package_version()


def _register_gymnasium_ids() -> None:
    """The built-in tasks' Gymnasium ids (:mod:`cooparm_mj.gym_ids`), when gymnasium is installed
    (the extra ``rl``), so that ``gymnasium.make`` finds them after ``import cooparm_mj``."""
    import importlib.util

    if importlib.util.find_spec("gymnasium") is None or importlib.util.find_spec("shimmy") is None:
        return
    from cooparm_mj.gym_ids import register_ids

    register_ids()


_register_gymnasium_ids()

__all__ = [
    "ConfigError",
    "ControlContext",
    "ControlOutput",
    "Controller",
    "CooparmError",
    "Gains",
    "Measurement",
    "Run",
    "Scenario",
    "__version__",
    "load_preset",
    "load_scenario",
    "preset_names",
    "register",
    "register_preset",
    "run_scenario",
    "scenario_from_mapping",
    "scenario_names",
    "simulate",
]
