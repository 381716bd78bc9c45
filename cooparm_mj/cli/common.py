"""Arguments shared by the subcommands: one flag per kind of file, one meaning per flag.

* ``--scenario FILE|NAME``: a scenario (a name of ``cooparm_mj/configs/scenarios/`` or a scenario file);
* ``--plant FILE``: a plant file (``[beam]``, ``[arms]``, ``[plant]``; a preset name works too);
* ``--preset NAME``: a preset (a name of ``cooparm_mj/configs/plants/`` or a plant file).

The older ``--config`` keeps working for this release with one deprecation line on stderr naming the
new flag. A plant file where a scenario goes (or the reverse) is a one-line error naming the flag.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from controllers.config import check_number
from controllers.errors import ConfigError
from cooparm_mj.plant.params import PlantConfig, load_config, load_preset, preset_names

__all__ = [
    "CONTROLLER_HELP",
    "add_experiment_args",
    "add_plant_args",
    "add_progress_arg",
    "add_scenario_args",
    "deprecated",
    "params_from_args",
    "progress_bar",
    "scenario_from_args",
    "scenario_spec",
]

CONTROLLER_HELP = (
    "a registered name (smc, smc-sat, smc-torque, ct, pd), package.module:factory, or path/to/file.py:factory "
    "(a factory of your own in a Python file; default: the scenario's)"
)
_PLANT_HELP = "plant file (TOML: [beam], [arms], [plant]; its preset key is its base)"


def deprecated(old: str, new: str) -> None:
    """The one line on stderr for an old spelling that still works in this release (printed once the
    input it came with has been read, so that bad input stays one line)."""
    print(f"cooparm: {old} is deprecated and will be removed; use {new}", file=sys.stderr)


def add_plant_args(p: argparse.ArgumentParser, *, scenario: bool = False) -> None:
    """``--plant FILE``, ``--preset NAME`` (and ``--scenario FILE|NAME`` when ``scenario``: check that
    scenario's plant) and the deprecated ``--config`` (a plant file)."""
    p.add_argument("--plant", type=Path, metavar="FILE", help=_PLANT_HELP)
    p.add_argument(
        "--preset", metavar="NAME", help=f"preset: {', '.join(preset_names())} or a plant file (default: paper)"
    )
    if scenario:
        p.add_argument("--scenario", metavar="FILE|NAME", help="use this scenario's plant (its preset or plant file)")
    p.add_argument("--config", type=Path, help=argparse.SUPPRESS)  # deprecated: --plant


def params_from_args(args: argparse.Namespace) -> PlantConfig:
    """The plant that ``--plant`` / ``--preset`` (or ``--scenario``) name; default the paper preset."""
    plant = args.plant
    if args.config is not None:
        if plant is not None:
            raise ConfigError("give --plant FILE (or the deprecated --config), not both")
        plant = args.config
    scenario = getattr(args, "scenario", None)
    if scenario is not None:
        if plant is not None or args.preset is not None:
            raise ConfigError("give --scenario or --plant/--preset, not both")
        from cooparm_mj.closedloop.scenario import load_scenario

        s = load_scenario(scenario)
        return dataclasses.replace(s.params, name=s.name)
    params = load_config(plant, preset=args.preset) if plant is not None else load_preset(args.preset or "paper")
    if args.config is not None:
        deprecated("--config FILE", "--plant FILE")
    return params


def add_scenario_args(
    p: argparse.ArgumentParser, *, default: str | None = "paper", plant: bool = True, old: bool = True
) -> None:
    """``--scenario FILE|NAME``, ``--plant FILE`` (the scenario on that plant) and, with ``old``, the
    deprecated ``--config`` (a scenario file)."""
    from cooparm_mj.closedloop.scenario import scenario_names

    shown = f" (default {default})" if default else " (default: the file's own)"
    p.add_argument(
        "--scenario",
        metavar="FILE|NAME",
        help=f"a scenario file or a named scenario: {', '.join(scenario_names())}{shown}",
    )
    if plant:
        p.add_argument(
            "--plant", type=Path, metavar="FILE", help="put the scenario on this plant file (replaces its preset/plant)"
        )
    if old:
        p.add_argument("--config", type=Path, help=argparse.SUPPRESS)  # deprecated: --scenario FILE


def scenario_spec(args: argparse.Namespace) -> str | None:
    """``--scenario`` or the deprecated ``--config`` (:func:`scenario_from_args` prints its
    deprecation line once the file has been read)."""
    if getattr(args, "config", None) is not None:
        if args.scenario is not None:
            raise ConfigError("give --scenario (or the deprecated --config), not both")
        return str(args.config)
    return args.scenario


def scenario_from_args(args: argparse.Namespace):
    """The :class:`~cooparm_mj.closedloop.scenario.Scenario` that ``--scenario`` / ``--plant`` /
    ``--duration`` name."""
    from cooparm_mj.closedloop.scenario import load_scenario

    scenario = load_scenario(scenario_spec(args), plant=getattr(args, "plant", None))
    if getattr(args, "duration", None) is not None:
        check_number("--duration", args.duration, "s", positive=True)
        scenario = dataclasses.replace(scenario, duration=args.duration)
    if getattr(args, "config", None) is not None:
        deprecated("--config FILE", "--scenario FILE")
    if getattr(args, "estimator", None) is not None:
        scenario = scenario.with_estimator(args.estimator)
    return scenario


def add_experiment_args(p: argparse.ArgumentParser, kind: str, *, shipped: str, default: str, runs: str) -> None:
    """``--KIND FILE|NAME`` (an experiments file, or a shipped one of ``shipped``, default
    ``default``), and ``--scenario FILE|NAME`` and ``--plant FILE`` that put ``runs`` on another
    scenario or on a plant file (``sweep``, ``evaluate``)."""
    p.add_argument(
        f"--{kind}", metavar="FILE|NAME", help=f"{kind} file, or a shipped one: {shipped} (default: {default})"
    )
    p.add_argument("--scenario", metavar="FILE|NAME", help=f"the scenario of {runs} (default: the file's)")
    p.add_argument("--plant", type=Path, metavar="FILE", help=f"put {runs} on this plant file (your own beam)")


def add_progress_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--progress",
        action="store_true",
        help="progress bar on stderr even when it is not a terminal (default: only on a terminal)",
    )


def progress_bar(args: argparse.Namespace, total: int, *, unit: str = "run", desc: str | None = None):
    """A tqdm bar on stderr when stderr is a terminal or ``--progress`` was given, else None."""
    if not (getattr(args, "progress", False) or sys.stderr.isatty()):
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit=unit, desc=desc, file=sys.stderr, dynamic_ncols=True)
