"""Arguments shared by the subcommands that take a system configuration."""

from __future__ import annotations

import argparse
from pathlib import Path

from cooparm_mj.plant.params import PRESETS, PlantConfig, load_config

__all__ = ["add_config_args", "params_from_args"]


def params_from_args(args: argparse.Namespace) -> PlantConfig:
    """The configuration that ``--config`` / ``--preset`` name (default: the paper preset)."""
    return load_config(args.config, preset=args.preset)


def add_config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", type=Path, help="TOML file of parameters (laid over its preset)")
    p.add_argument("--preset", choices=PRESETS, help="named preset (default: paper, or the file's own)")
