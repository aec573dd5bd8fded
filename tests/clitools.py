"""Running the installed ``granstress`` console script in the CLI tests."""

from __future__ import annotations

import os
import signal
import sys
from pathlib import Path

#: Environment of the subprocesses (a fixed terminal width for rich's output).
ENV = {**os.environ, "COLUMNS": "100"}


def granstress_command() -> list[str]:
    """The console script next to the interpreter (the installed entry point)."""
    script = Path(sys.executable).with_name("granstress")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "granstress"]


def default_sigint() -> None:
    """``preexec_fn`` of a child that is sent SIGINT: the default disposition, whatever
    this process inherited (a background job or ``trap '' INT`` starts the test run with
    SIGINT ignored, and the program rightly keeps an inherited SIG_IGN)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
