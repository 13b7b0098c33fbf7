"""Progress of a run on stderr: a bar on a terminal, plain log lines otherwise."""

import sys
import time

from tqdm import tqdm


class NullProgress:
    """No output at all (the library's default)."""

    def start(self, total, dt, n):
        pass

    def update(self, step, t, core_seconds):
        pass

    def warn(self, message):
        pass

    def note(self, message):
        pass

    def close(self):
        pass


class QuietProgress(NullProgress):
    """No progress, but warnings found during the run on stderr (``sphswe run -q``)."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr

    def warn(self, message):
        print(f"sphswe: warning: {message}", file=self.stream, flush=True)


class Progress:
    """Progress on stderr: a bar on a terminal, plain log lines otherwise."""

    def __init__(self, stream=None, interval=10.0):
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.interval = interval
        self.bar = None

    def start(self, total, dt, n):
        self.total, self.n, self.t0 = total, n, time.perf_counter()
        self.last = self.t0
        if self.tty:
            self.bar = tqdm(total=total, file=self.stream, unit="step", dynamic_ncols=True)
        else:
            print(
                f"sphswe: {n} particles, {total} steps of dt={dt:.6g}", file=self.stream, flush=True
            )

    def update(self, step, t, core_seconds):
        rate = self.n * step / core_seconds if core_seconds > 0 else 0.0
        if self.bar is not None:
            self.bar.n = step
            self.bar.set_postfix_str(f"t={t:.4g} {rate:.3g} particle-steps/s", refresh=True)
            return
        now = time.perf_counter()
        if now - self.last >= self.interval or step == self.total:
            self.last = now
            elapsed = now - self.t0
            eta = elapsed / step * (self.total - step) if step else float("nan")
            print(
                f"sphswe: step {step}/{self.total} t={t:.6g} {rate:.3g} particle-steps/s "
                f"ETA {eta:.0f} s",
                file=self.stream,
                flush=True,
            )

    def warn(self, message):
        self._line(f"sphswe: warning: {message}")

    def note(self, message):
        """A line of information (not a warning: silenced by --quiet)."""
        self._line(f"sphswe: {message}")

    def _line(self, text):
        if self.bar is not None:
            self.bar.write(text, file=self.stream)
        else:
            print(text, file=self.stream, flush=True)

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None
