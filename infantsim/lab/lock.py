"""One run per output folder: `DIR/.infantsim.lock`, held with flock(2) and naming its
holder (PID and host). The kernel releases a flock when its process dies, also by
kill -9, so a lock left behind by a killed run is stale by construction and the next run
takes it over. (flock is per host: two machines writing one folder over NFS are not
kept apart.)"""

from __future__ import annotations

import fcntl
import json
import os
import socket
import time
from pathlib import Path

from ..errors import InfantsimError

NAME = ".infantsim.lock"


class FolderLock:
    def __init__(self, folder: Path, command: str):
        self.path, self.command, self.fd = Path(folder) / NAME, command, None

    def __enter__(self) -> FolderLock:
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(fd)
            os.close(fd)
            raise InfantsimError(f"{self.path.parent} is in use by another run ({holder}); "
                                 "wait for it to finish, or choose another --out") from None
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


def _holder(fd: int) -> str:
    try:
        info = json.loads(os.pread(fd, 4096, 0) or b"{}")
        return f"{info.get('command', 'infantsim')}, PID {info['pid']} on {info['host']}"
    except (ValueError, KeyError, OSError):
        return "a process that holds its lock"
