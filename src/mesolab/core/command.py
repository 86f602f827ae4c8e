"""What the scenario subcommands of engine runs share (``mesolab silo``, ``dem``, ``fem``).

Each takes a scenario file, ``--out``, ``--resume``, ``--overwrite`` and ``--set`` (the top-level
CLI adds ``--quiet`` and ``--threads``), picks its thread count, validates the scenario
before anything is written and runs it. This module holds those steps once.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Iterator
from pathlib import Path

from mesolab.overrides import add_set_argument, scenario_tables


def add_scenario_arguments(parser: argparse.ArgumentParser, command: str,
                           scenario_help: str, note: str) -> None:
    """The positional ``SCENARIO.toml`` and ``--out`` / ``--resume`` / ``--overwrite``.

    ``command`` names the default result folder, ``<command>-<scenario name>``;
    ``note`` becomes the help's epilog.
    """
    parser.epilog = note
    parser.add_argument("scenario", metavar="SCENARIO.toml", help=scenario_help)
    parser.add_argument("--out", metavar="DIR", default=None,
                        help=f"result folder (default: {command}-<scenario name>)")
    parser.add_argument("--resume", action="store_true",
                        help="continue the interrupted run in --out from its checkpoint.npz")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace results already in --out")
    add_set_argument(parser)


def read_scenario(args: argparse.Namespace) -> dict:
    """The scenario file's tables with the command line's ``--set`` applied."""
    return scenario_tables(args.scenario, getattr(args, "assignments", []))


def output_folder(args: argparse.Namespace, command: str) -> Path:
    """``--out``, or ``<command>-<scenario file's stem>`` in the working folder."""
    return Path(args.out) if args.out else Path(f"{command}-{Path(args.scenario).stem}")


def beside_scenario(args: argparse.Namespace, path: str | None) -> str | None:
    """A file named in the scenario (a mesh), found beside the scenario file when the
    name is relative, wherever the command starts; ``None`` stays ``None``."""
    if path is None or Path(path).is_absolute():
        return path
    return str(Path(args.scenario).resolve().parent / path)


def quiet(args: argparse.Namespace) -> bool:
    """Whether ``--quiet`` was given."""
    return bool(getattr(args, "quiet", False))


def show_progress(args: argparse.Namespace) -> bool:
    """A progress bar only on a terminal and without ``--quiet``."""
    return not quiet(args) and sys.stderr.isatty()


@contextlib.contextmanager
def thread_count(args: argparse.Namespace, one_by_default: bool) -> Iterator[None]:
    """Run the block on one thread unless ``--threads`` was given, if ``one_by_default``.

    Engine runs whose step is a few short parallel loops (one fork/join each) lose badly
    when a thread is descheduled on shared cores, so they take threads only when asked
    (the silo and FEM help notes give the measurements). The previous count is restored.
    """
    import numba

    previous = numba.get_num_threads()
    if one_by_default and getattr(args, "threads", None) is None:
        numba.set_num_threads(1)
    try:
        yield
    finally:
        numba.set_num_threads(previous)
