"""What a benchmark's result table records of how it was made: the repository's commit and the command line."""
from __future__ import annotations

import shlex
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def head_commit(root: Path = ROOT) -> str:
    """The short hash of the checked-out commit of the repository at root ("" outside a git checkout).

    Parameters
    ----------
    root : pathlib.Path
        A directory inside the repository (default: this package's checkout).

    Returns
    -------
    str
        `git rev-parse --short HEAD`, or "" when git fails.
    """
    proc = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, text=True)
    return proc.stdout.strip() if proc.returncode == 0 else ""


def code_commit(root: Path = ROOT) -> str:
    """The commit of the package's code, "-dirty" when postproc/ or inputs/ has uncommitted changes.

    The stamp an analysis or a report records of the code that made it (benchmarks/fidelity.py reads it back).

    Parameters
    ----------
    root : pathlib.Path
        As for head_commit.

    Returns
    -------
    str
        head_commit(root) and "-dirty" when `git status --porcelain -- postproc inputs` lists a file ("" outside git).
    """
    head = head_commit(root)
    if not head:
        return ""
    st = subprocess.run(["git", "status", "--porcelain", "--", "postproc", "inputs"], cwd=root, capture_output=True,
                        text=True)
    return head + ("-dirty" if st.returncode or st.stdout.strip() else "")


def command_line(script: str, argv) -> str:
    """The command that made a table, as a user types it from the repository's root.

    Parameters
    ----------
    script : str
        The script's path from the root, e.g. "benchmarks/phi_min_caging.py".
    argv : sequence
        Its arguments (paths or strings).

    Returns
    -------
    str
        "python SCRIPT ARG ..." with each argument shell-quoted.
    """
    return " ".join(["python", script, *(shlex.quote(str(a)) for a in argv)])


def made_by(script: str, argv) -> str:
    """The provenance line of a result table: "commit HASH; `python SCRIPT ARG ...`".

    Parameters
    ----------
    script : str
        The script's path from the root.
    argv : sequence
        Its arguments.

    Returns
    -------
    str
        The line, Markdown (the command in backticks).
    """
    return f"commit {head_commit()}; `{command_line(script, argv)}`"
