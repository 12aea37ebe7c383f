"""Snakemake dry runs inside the test process, through snakemake's own command-line entry point.

A new interpreter per dry run spends ~2 s importing snakemake and its SLURM executor plugin (which imports pandas
and sqlalchemy); in this process that import is paid once and a dry run of the workflow takes a few tenths of a
second. The fast test subset (`pytest -m "not lammps"`) has a dozen dry runs, so this is where its minute goes.
Runs that execute jobs (LAMMPS, a SLURM cluster) keep their own `snakemake` subprocess.
"""
from __future__ import annotations

import contextlib
import io
import os
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path


def dry_run(args: Sequence[str], cwd: str | Path | None = None,
            env: Mapping[str, str] | None = None) -> subprocess.CompletedProcess:
    """`snakemake ARGS` in this process, with its stdout and stderr captured.

    Parameters
    ----------
    args : sequence of str
        snakemake's command-line arguments (without the program name); a dry run should include ``-n``.
    cwd : str or Path, optional
        Working directory for the run (restored afterwards).
    env : mapping, optional
        The whole environment for the run (restored afterwards); default: this process's.

    Returns
    -------
    subprocess.CompletedProcess
        args, returncode (snakemake's exit status), stdout and stderr as text, as from ``subprocess.run``.
    """
    from snakemake.cli import main

    out, err = io.StringIO(), io.StringIO()
    old_cwd, old_env = os.getcwd(), dict(os.environ)
    try:
        if env is not None:
            os.environ.clear()
            os.environ.update(env)
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                main(list(args))
                code = 0
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    finally:
        os.chdir(old_cwd)
        os.environ.clear()
        os.environ.update(old_env)
    return subprocess.CompletedProcess(list(args), code, out.getvalue(), err.getvalue())
