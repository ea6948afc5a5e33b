"""One run per output folder: `DIR/.infantsim.lock`, held with flock(2) and naming its
holder (PID and host). The kernel releases a flock when its process dies, also by
kill -9, so a lock left behind by a killed run is stale by construction and the next run
takes it over. (flock is per host: two machines writing one folder over NFS are not
kept apart.)

Locks cover nested folders: a run into G/x and a run into G would write over each other
(G/x may be G's paradigm folder), so whoever takes a lock then looks for a held lock in
every folder above its own (up to the root) and every folder below it (not in hidden
folders or through links, at most WALK_LIMIT folders), and gives its lock up if it finds
one. Each looks only after taking its own lock, so of two runs starting at once at least
one sees the other."""

from __future__ import annotations

import fcntl
import json
import os
import socket
import time
from pathlib import Path

from ..errors import InfantsimError

NAME = ".infantsim.lock"
# folders looked at below a lock (ours, a work bound set before any result; it shapes no
# result, only how far a nested run is looked for): results folders hold a
# few dozen; a run into a large tree (--out ~) must not walk it all before starting
WALK_LIMIT = 10_000


class FolderLock:
    def __init__(self, folder: Path, command: str):
        self.path, self.command, self.fd = Path(folder) / NAME, command, None

    def __enter__(self) -> FolderLock:
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
        for attempt in range(3):        # another's look at this lock holds it for a moment
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if attempt < 2:
                    time.sleep(0.05)
                    continue
                holder = _holder(fd)
                os.close(fd)
                raise InfantsimError(f"{self.path.parent} is in use by another run ({holder}); "
                                     "wait for it to finish, or choose another --out") from None
        try:
            nested = _nested_holder(self.path.parent)
        except BaseException:
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)
            raise
        if nested is not None:
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)
            where, holder = nested
            here = self.path.parent
            how = (f"{here} is inside {where}" if where in Path(os.path.realpath(here)).parents
                   else f"{here} holds {where}")
            raise InfantsimError(f"{how}, which another run is writing ({holder}); wait for "
                                 "it to finish, or choose a folder outside it")
        os.ftruncate(fd, 0)
        os.write(fd, (json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                                  "since": time.strftime("%Y-%m-%d %H:%M:%S"),
                                  "command": self.command}) + "\n").encode())
        self.fd = fd
        return self

    def __exit__(self, *exc) -> None:
        if self.fd is not None:
            os.ftruncate(self.fd, 0)
            fcntl.flock(self.fd, fcntl.LOCK_UN)
            os.close(self.fd)
            self.fd = None


def _probe(path: Path) -> str | None:
    """The holder of the lock file `path` if a live process holds it; None if it is free
    or there is none."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError:
        return None
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return _holder(fd)
    except OSError:
        return None
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


def _nested_holder(folder: Path) -> tuple[Path, str] | None:
    """(folder, holder) of a held lock above or below `folder`, if any."""
    here = Path(os.path.realpath(folder))
    for up in here.parents:
        holder = _probe(up / NAME)
        if holder is not None:
            return up, holder
    for seen, (root, dirs, files) in enumerate(os.walk(here)):   # links are not followed
        if seen >= WALK_LIMIT:
            break
        dirs[:] = [d for d in dirs if not d.startswith(".")]   # temp folders, .git, caches
        if NAME in files and root != str(here):
            holder = _probe(Path(root) / NAME)
            if holder is not None:
                return Path(root), holder
    return None


def _holder(fd: int) -> str:
    try:
        info = json.loads(os.pread(fd, 4096, 0) or b"{}")
        return f"{info.get('command', 'infantsim')}, PID {info['pid']} on {info['host']}"
    except (ValueError, KeyError, OSError):
        return "a process that holds its lock"
