"""The command line's exit codes."""

from __future__ import annotations

#: Exit codes.
EXIT_FAILED = 1


EXIT_INPUT_ERROR = 2


EXIT_SCHEDULER_LOST = 3


EXIT_INTERRUPTED = 130


EXIT_TERMINATED = 143


EXIT_BROKEN_PIPE = 141
