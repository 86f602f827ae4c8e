"""The ``mesolab`` command line.

Subcommands are thin: each parses its options, then calls the Python API of its
subpackage. Bad input (:class:`mesolab.errors.InputError`) prints one line and exits
with status 2; an unexpected failure exits with status 1.

Subpackages that own a subcommand (``dic``, ``silo``) expose in their ``cli`` module
``add_arguments(parser)`` and ``run(args) -> int``; they are imported lazily so that
``mesolab --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from mesolab import __version__
from mesolab.errors import InputError

DESCRIPTION = """\
mesolab: meso-scale discrete models of brittle and granular materials
(Kozicki 2007: Lattice Geometrical Model, digital image correlation, silo automata,
sphere DEM and explicit FEM in one engine framework, and the two coupled).

Start with `mesolab demo`: it builds a 2D concrete specimen, pulls it apart until it
breaks (about a minute) and tells you where the pictures are. Then copy a scenario
from examples/ and run it with `mesolab run SCENARIO.toml`.
"""

EPILOG = """\
examples:
  mesolab demo --out demo-run
  mesolab run examples/tension_2d.toml --out runs/tension
  mesolab run examples/tension_2d.toml --out runs/tension --resume   # after Ctrl-C
  mesolab run examples/tension_2d.toml --set material.p=0.3 --out runs/p03
  mesolab sweep examples/tension_2d.toml --vary specimen.seed=1..5 --out runs/seeds
  mesolab dic ref.png def1.png def2.png --subset 31 --step 10 --method icgn --out dic
  mesolab silo examples/silo/mass_flow.toml --out silo
  mesolab dem examples/dem/oedometric.toml --out dem
  mesolab fem examples/fem/uniaxial_extension.toml --out fem
  mesolab couple examples/coupling/impact.toml --out couple
  mesolab bench

Exit status: 0 success, 2 bad input (one-line message), 1 internal failure,
130 interrupted (Ctrl-C), 141 the output pipe closed (`| head`).
"""

# subcommand -> module exposing add_arguments(parser) and run(args) -> int
_DELEGATED = {
    "demo": ("mesolab.lattice.cli", "add_demo_arguments", "run_demo",
             "run the embedded default: a 2D three-phase concrete specimen in tension, to failure"),
    "run": ("mesolab.lattice.cli", "add_run_arguments", "run_scenario",
            "run a lattice scenario file (TOML)"),
    "sweep": ("mesolab.lattice.sweep", "add_arguments", "run",
              "run a lattice scenario over a grid of key values (seeds, parameters) and "
              "tabulate the results"),
    "verify": ("mesolab.lattice.verify", "add_arguments", "run",
               "re-run the thesis's Chapter 5 checks and write a report"),
    "dic": ("mesolab.dic.cli", "add_arguments", "run",
            "digital image correlation: displacement and strain maps from images"),
    "silo": ("mesolab.silo.cli", "add_arguments", "run",
             "cellular automata for granular flow in silos"),
    "dem": ("mesolab.dem.cli", "add_arguments", "run",
            "sphere discrete element method (App. B): deposition, oedometric and triaxial "
            "compression, bonded tension and bending"),
    "fem": ("mesolab.fem.cli", "add_arguments", "run",
            "explicit finite elements (App. B): tetrahedral beams in extension, waves, a "
            "cantilever"),
    "couple": ("mesolab.coupling.cli", "add_arguments", "run",
               "DEM spheres on an explicit FEM solid (App. B's further step): impact, "
               "granular load on a column"),
    "bench": ("mesolab.lattice.bench", "add_arguments", "run",
              "print throughput figures for this machine"),
}


def _add_common(parser: argparse.ArgumentParser, default=None) -> None:
    """``--quiet`` and ``--threads``, taken before the command or after it.

    The subcommands' copies default to ``argparse.SUPPRESS``, so that an option given
    before the command (``mesolab --threads 1 dic ...``) is not reset by the
    subcommand's own default.
    """
    parser.add_argument("--quiet", action="store_true",
                        default=False if default is None else default,
                        help="no progress bar or chatter")
    parser.add_argument("--threads", type=int, default=default, metavar="N",
                        help="number of compute threads (default: all cores, but 1 for silo, "
                             "dem, fem and couple runs, see their help; at most the cores "
                             "Numba sees)")


def _command_word(argv: list[str]) -> str | None:
    """The first word of ``argv`` that is neither an option nor ``--threads``' value."""
    skip = False
    for word in argv:
        if skip:
            skip = False
        elif word == "--threads":
            skip = True
        elif not word.startswith("-"):
            return word
    return None


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """Build the argument parser; only the chosen subcommand's module is imported."""
    parser = argparse.ArgumentParser(
        prog="mesolab", description=DESCRIPTION, epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"mesolab {__version__}")
    _add_common(parser)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    wanted = _command_word(argv) if argv else None
    for name, (module, adder, _runner, helptext) in _DELEGATED.items():
        p = sub.add_parser(name, help=helptext, description=helptext,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        if name == wanted:
            getattr(importlib.import_module(module), adder)(p)
            _add_common(p, default=argparse.SUPPRESS)
    return parser


def _set_threads(threads: int | None) -> None:
    if threads is None:
        return
    if threads < 1:
        raise InputError(f"--threads must be >= 1 (got {threads})")
    import numba

    # numba.set_num_threads, not the NUMBA_NUM_THREADS variable: the subcommand's module
    # has imported Numba by now, and once the thread pool runs a changed variable makes
    # every later compilation fail ("Cannot set NUMBA_NUM_THREADS to a different value
    # once the threads have been launched"), i.e. every run on a fresh kernel cache
    available = numba.config.NUMBA_NUM_THREADS
    if threads > available:
        # said, not refused: a scenario written on a larger machine should still run here
        print(f"mesolab: --threads {threads} is more than the {available} Numba sees "
              f"here; using {available}", file=sys.stderr)
    numba.set_num_threads(min(threads, available))


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``mesolab`` command; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        parser = build_parser(argv)      # imports the subcommand's module (seconds)
    except KeyboardInterrupt:
        print("\nmesolab: interrupted before the run started; nothing was written",
              file=sys.stderr)
        return 130
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    module, _adder, runner, _help = _DELEGATED[args.command]
    try:
        _set_threads(getattr(args, "threads", None))
        return int(getattr(importlib.import_module(module), runner)(args) or 0)
    except InputError as error:
        print(f"mesolab {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        # said from what is on disk: an interruption during set-up, or a second signal
        # before the first checkpoint, leaves no checkpoint to resume
        from mesolab.core.checkpoint import interruption_note

        note = interruption_note()
        if note is None:
            note = ("the results written so far stay in --out; dic keeps no checkpoint "
                    "(run again with --overwrite)" if args.command == "dic"
                    else "no results were written")
        print(f"\nmesolab {args.command}: interrupted; {note}", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader of stdout has gone (`mesolab sweep --dry-run | head`): stop quietly,
        # as Unix tools do, with the shell's status for SIGPIPE; stdout is pointed at
        # devnull so that Python's flush at exit cannot raise the same error again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + 13
    finally:
        checkpoint = sys.modules.get("mesolab.core.checkpoint")
        if checkpoint is not None:
            checkpoint.forget_output()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
