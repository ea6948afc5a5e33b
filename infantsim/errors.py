"""Errors a user can cause. The CLI prints the message on one line and exits 2."""


class InfantsimError(Exception):
    """Bad input: the message says what is wrong and how to fix it."""


class LayoutError(InfantsimError):
    """A malformed maze layout; carries the line and column (1-based) of the fault."""

    def __init__(self, source: str, line: int, column: int, message: str):
        self.source, self.line, self.column = source, line, column
        super().__init__(f"{source}:{line}:{column}: {message}")


class Interrupted(Exception):
    """Ctrl-C or SIGTERM stopped a run; the message says what was kept and how to resume."""


class InfantsimWarning(UserWarning):
    """Input that runs but is probably not what was meant (the CLI prints one line)."""


# what to do about an operating-system error, by errno name
_OS_ADVICE = {
    "ENOSPC": "no space left on the device; free some space and run the same command again "
              "(finished subjects are kept)",
    "EDQUOT": "the disk quota is exceeded; free some space and run the same command again "
              "(finished subjects are kept)",
    "ENAMETOOLONG": "the name is too long for the file system; choose a shorter one",
    "EACCES": "permission denied; choose a folder you may write to (or read the file as its owner)",
    "EPERM": "operation not permitted; choose another folder",
    "EISDIR": "a folder where a file was expected; give a file",
    "ENOTDIR": "a file where a folder was expected; give a folder",
    "ELOOP": "too many levels of symbolic links; give the real path",
    "EROFS": "the file system is read-only; choose another folder",
    "EMFILE": "too many open files; run with fewer --workers",
}


def os_error_message(e: OSError) -> str:
    """One line for an OS error: the path, what happened and what to do."""
    import errno
    name = errno.errorcode.get(e.errno or 0, "")
    path = e.filename if e.filename is not None else ""
    path = str(path)
    if len(path) > 80:
        path = path[:40] + "..." + path[-30:]
    what = _OS_ADVICE.get(name, f"{e.strerror or e}; check the path")
    return f"{path}: {what}" if path else what
