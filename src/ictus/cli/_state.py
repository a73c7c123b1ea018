"""Process-wide CLI flags set by the root callback."""

VERBOSE = False

#: What a long-running command says when Ctrl+C or SIGTERM ends it (``ictus serve``: "stopped serving DIR"); the
#: one line is otherwise "interrupted …; nothing half-written was left behind". Reset at every ``main()``.
STOPPED: str | None = None
