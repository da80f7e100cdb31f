"""What the experiment scripts share: the saved run configuration, result files, one-line errors, tables."""

from __future__ import annotations

import argparse
import json
import platform
import sys
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from perception.io import write_text
from seamless_sim.provenance import relative_to_repo, source_state
from seamless_sim.tasks import MODES

__all__ = [
    "add_task_map_arguments",
    "check_task_map_arguments",
    "fail",
    "markdown_table",
    "run_config",
    "write_results",
]


def run_config(
    script: str,
    args: argparse.Namespace,
    argv: Sequence[str] | None,
    *,
    paths: Sequence[str] = (),
    extra: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The configuration saved with a script's results: command, arguments, versions, source state.

    Args:
        script: The script's file name, e.g. ``"exp2_mood.py"``.
        args: Its parsed arguments; every ``Path`` value, and the arguments named in ``paths``, are written
            relative to the repository.
        argv: The arguments ``main`` was given (None: ``sys.argv[1:]``).
        paths: Names of string arguments that hold paths.
        extra: More entries, written after the versions and before the source state.

    Returns:
        ``{"command", "args", "python", "numpy", **extra, "source"}``.
    """
    cmd = f"experiments/{script} " + " ".join(sys.argv[1:] if argv is None else argv)
    values = {
        k: relative_to_repo(v) if isinstance(v, Path) or (k in paths and v is not None) else v
        for k, v in vars(args).items()
    }
    return {
        "command": cmd.strip(),
        "args": values,
        "python": platform.python_version(),
        "numpy": np.__version__,
        **dict(extra or {}),
        "source": source_state(),
    }


def write_results(path: Path, doc: Mapping[str, Any], *, indent: int = 1) -> Path:
    """Write a results document as JSON (atomically, newline at the end); returns the path."""
    return write_text(Path(path), json.dumps(doc, indent=indent) + "\n")


def fail(script: str, exc: BaseException) -> int:
    """Report an error of a script's run in one line on stderr, ``script: error: Type: message``; returns 2."""
    print(f"{script}: error: {type(exc).__name__}: {exc}", file=sys.stderr)
    return 2


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[object]], align: Sequence[str] = ()) -> str:
    """A markdown table: ``| a | b |`` lines, the rule row ``---`` (``---:`` where ``align`` says ``"r"``).

    Args:
        header: Column titles.
        rows: Cells per row (written with ``str``).
        align: Per column ``"l"`` (default) or ``"r"``.

    Returns:
        The table, one line per row, ending in a newline.
    """
    rule = ["---:" if (align[i] if i < len(align) else "l") == "r" else "---" for i in range(len(header))]
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(rule) + " |"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def add_task_map_arguments(parser: argparse.ArgumentParser | argparse._ArgumentGroup, task: str) -> None:
    """Add the ``--mode serial|ray``, ``--address`` and ``--workers`` flags of a script's ``map_tasks``.

    Args:
        parser: The parser, or the argument group the flags belong to.
        task: What one task is, for the help text (e.g. ``"GA run"``).
    """
    mode_help = f"serial: {task} after {task} in this process; ray: each {task} as a Ray task"
    address_help = "with --mode ray: cluster to join (auto, HOST:6379; default: local)"
    parser.add_argument("--mode", choices=MODES, default="serial", help=mode_help)
    parser.add_argument("--address", default=None, help=address_help)
    parser.add_argument("--workers", type=int, default=0,
                        help="with --mode ray, no --address: CPUs of the local cluster (0: all)")  # fmt: skip


def check_task_map_arguments(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Exit with a usage error for the flags of :func:`add_task_map_arguments` that do not go together."""
    if args.address is not None and args.mode != "ray":
        parser.error("--address needs --mode ray")
    if args.workers < 0:
        parser.error("--workers must be >= 0")
