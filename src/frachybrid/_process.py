"""Child processes that do not outlive their parent (sweep workers, the app's simulation worker)."""

from __future__ import annotations

import os
import sys
import time

__all__ = ["exit_with_parent"]


def exit_with_parent(parent: int, immediate: bool = True) -> None:
    """Worker initializer: end this process when ``parent`` dies (``kill -9`` included).

    A daemon thread checks ``os.getppid()`` every second.  With ``immediate`` (Linux), the kernel
    also sends SIGKILL at once (``PR_SET_PDEATHSIG``); that signal follows the *thread* that forked
    the worker, so only a caller that forks from a thread living as long as the process (a sweep's
    submitting thread) asks for it."""
    import contextlib
    import signal
    import threading

    if immediate and sys.platform.startswith("linux"):
        import ctypes

        with contextlib.suppress(OSError):  # a libc of another name: the thread below still watches
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG = 1

    def watch() -> None:
        while True:
            if os.getppid() != parent:
                os._exit(1)
            time.sleep(1.0)

    if os.getppid() != parent:
        os._exit(1)
    threading.Thread(target=watch, name="frachybrid-parent-watch", daemon=True).start()
