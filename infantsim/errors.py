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
