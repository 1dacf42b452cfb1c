"""Campaign progress: runs done, failed and the estimated time left. On a terminal a
tqdm bar; otherwise (a log file, CI) a plain line at most every ``every_s`` seconds and
at the end. The rate and the time left count only the runs finished in this session
(runs found on disk at the start took no time now)."""

from __future__ import annotations

import sys
import time


def _eta(seconds: float) -> str:
    if seconds != seconds or seconds == float("inf"):
        return "?"
    s = int(round(seconds))
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    def __init__(self, total: int, done: int = 0, failed: int = 0, *, stream=None, tty: bool | None = None,
                 every_s: float = 5.0):
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)()) if tty is None else tty
        self.total, self.done, self.failed = total, done, failed
        self.done0 = done
        self.t0 = time.perf_counter()
        self.every_s = every_s
        self._last = -float("inf")
        self._bar = None
        if self.tty:
            from tqdm import tqdm

            self._bar = tqdm(total=total, initial=done, unit="run", file=self.stream, dynamic_ncols=True,
                             bar_format="{l_bar}{bar}| {n}/{total} runs [{elapsed}<{remaining}{postfix}]")
            self._bar.set_postfix_str(f"{failed} failed")

    def start(self) -> None:
        """Start the clock of the rate and the estimate (when the workers are ready)."""
        self.t0 = time.perf_counter()

    def note(self, text: str) -> None:
        if self._bar is not None:
            self._bar.write(text, file=self.stream)
        else:
            print(text, file=self.stream, flush=True)

    def rate(self) -> float:
        """Runs per second in this session."""
        el = time.perf_counter() - self.t0
        return (self.done - self.done0) / el if el > 0 else 0.0

    def eta_s(self) -> float:
        r = self.rate()
        return (self.total - self.done) / r if r > 0 else float("inf")

    def line(self) -> str:
        return (f"campaign: {self.done}/{self.total} runs done, {self.failed} failed, "
                f"{self.rate() * 60:.1f} runs/min, ETA {_eta(self.eta_s())}")

    def update(self, failed: bool = False) -> None:
        self.done += 1
        self.failed += bool(failed)
        if self._bar is not None:
            self._bar.set_postfix_str(f"{self.failed} failed", refresh=False)
            self._bar.update(1)
            return
        now = time.perf_counter()
        if now - self._last >= self.every_s or self.done == self.total:
            self._last = now
            print(self.line(), file=self.stream, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
