"""One `couette run` per run directory: an exclusive lock on RUN_DIR/run.lock holding the owner's pid.

The lock is a kernel flock, so it dies with its process: a lock file left by a killed run (a stale pid)
never blocks. The file is removed when the run ends, so a refused or finished command leaves nothing behind. A second run on a directory in use is refused at once, naming the other run's pid.
"""
from __future__ import annotations

import fcntl
import functools
import os
from pathlib import Path

LOCK_NAME = "run.lock"


class RunDirBusy(RuntimeError):
    """Another process holds the run directory's lock."""


class RunLock:
    """Context manager: hold run_dir's lock, or raise RunDirBusy naming the holder's pid.

    Parameters
    ----------
    run_dir : str or Path
        The run directory; the lock is its run.lock (nothing is locked if the directory does not exist).
    """

    def __init__(self, run_dir: str | Path):
        self.path = Path(run_dir) / LOCK_NAME
        self.fh = None

    def __enter__(self):
        if not self.path.parent.is_dir():
            return self  # nothing to lock; the run itself reports the missing directory
        while True:
            fh = open(self.path, "a+")
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                fh.seek(0)
                pid = fh.read().strip() or "?"
                fh.close()
                raise RunDirBusy(f"{self.path.parent} is in use by another couette run (pid {pid}, lock "
                                 f"{self.path}); wait for it to end (a lock of a dead process does not block)") from None
            try:
                same = os.stat(self.path).st_ino == os.fstat(fh.fileno()).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            fh.close()  # its holder removed the file as we opened it: lock the new one
        fh.seek(0)
        fh.truncate()
        fh.write(f"{os.getpid()}\n")
        fh.flush()
        self.fh = fh
        return self

    def __exit__(self, *exc):
        if self.fh is not None:
            self.path.unlink(missing_ok=True)  # while still locked: a waiting opener then sees a new inode
            fcntl.flock(self.fh, fcntl.LOCK_UN)
            self.fh.close()
            self.fh = None
        return False


def locked(func):
    """Wrap a CLI handler whose args carry run_dir (run) or out (render) so that it runs under the lock.

    Parameters
    ----------
    func : callable
        The handler, func(args) -> int.

    Returns
    -------
    callable
        The handler running inside RunLock of args.run_dir or args.out.
    """

    @functools.wraps(func)
    def wrapper(args):
        with RunLock(getattr(args, "run_dir", None) or args.out):
            return func(args)

    return wrapper
