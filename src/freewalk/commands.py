"""Registry of the subcommands that live outside cli.py: each adds its parser."""

from __future__ import annotations

import argparse
from collections.abc import Callable

SUBCOMMANDS: list[Callable[[argparse._SubParsersAction[argparse.ArgumentParser]], None]] = []


def _register() -> None:
    from freewalk.fitting.command import add_fit_command

    SUBCOMMANDS.append(add_fit_command)

    from freewalk.designer.cli import add_design_command

    SUBCOMMANDS.append(add_design_command)

    from freewalk.sensing.command import add_radar_command, add_segments_command

    SUBCOMMANDS.append(add_radar_command)
    SUBCOMMANDS.append(add_segments_command)

    from freewalk.datasets.command import add_dataset_command

    SUBCOMMANDS.append(add_dataset_command)


_register()
