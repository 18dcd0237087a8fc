"""Single key presses from the terminal for the dashboard (no Enter needed).

Only when stdin is a terminal: the terminal is put in cbreak mode (no echo, keys
delivered at once; Ctrl-C still interrupts) and restored on exit, whatever happens.
Without a terminal (pipes, CI) there are simply no keys.
"""

from __future__ import annotations

import os
import select
import sys
import time


class Keys:
    def __init__(self):
        self.fd = None
        self._saved = None
        if sys.stdin.isatty():
            import termios
            import tty

            self.fd = sys.stdin.fileno()
            self._saved = termios.tcgetattr(self.fd)
            tty.setcbreak(self.fd)

    def read(self, timeout: float) -> str | None:
        """One key, or None after ``timeout`` seconds (then it just waited)."""
        if self.fd is None:
            time.sleep(timeout)
            return None
        ready, _, _ = select.select([self.fd], [], [], timeout)
        if not ready:
            return None
        return os.read(self.fd, 1).decode(errors="ignore") or None

    def close(self) -> None:
        if self.fd is not None and self._saved is not None:
            import termios

            termios.tcsetattr(self.fd, termios.TCSADRAIN, self._saved)
            self.fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
