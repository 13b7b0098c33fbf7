"""The library's exceptions, one hierarchy; the CLI alone maps them to exit codes.

Library code raises, it never prints or exits. Every exception carries its exit code:

=========================  ====  =============================================
:class:`SphsweError`          1  anything else that stops sphswe
:class:`InputError`           2  invalid scenario, option or path (nothing written)
:class:`UnstableRunError`     3  the run became numerically unstable (files kept)
:class:`InterruptedRun`     130  stopped by SIGINT (Ctrl-C); checkpointed, resumable
                            143  stopped by SIGTERM; checkpointed, resumable
=========================  ====  =============================================
"""

import signal


def one_line(exc):
    """An exception's message as one line: line breaks the user typed (in a key, a value)
    escaped."""
    return str(exc).replace("\r", "\\r").replace("\n", "\\n")


def shorten(value, n=120):
    """``repr(value)`` for a message, cut to ``n`` characters: a value can be megabytes, or
    an integer whose decimal form Python refuses to write."""
    try:
        text = repr(value)
    except ValueError:
        return f"an integer of about {int(value.bit_length() * 0.30103)} digits"
    return text if len(text) <= n else text[:n] + f"... ({len(text):,} characters)"


class SphsweError(Exception):
    """Anything that stops sphswe; exit code 1."""

    exit_code = 1


class InputError(SphsweError):
    """Invalid scenario, option or path; exit code 2. The message names the key or value."""

    exit_code = 2


class RunStopped(SphsweError):
    """A run that ended before its last step; its files (in ``run_dir``) stay valid."""

    def __init__(self, message, run_dir=None, hint=None):
        super().__init__(message)
        self.run_dir = run_dir
        self.hint = hint


class UnstableRunError(RunStopped):
    """The run became numerically unstable and was stopped; exit code 3."""

    exit_code = 3


class InterruptedRun(RunStopped):
    """The run was stopped by a signal: exit 130 for SIGINT, 143 (128 + 15) for SIGTERM."""

    def __init__(self, message, run_dir=None, hint=None, signum=signal.SIGINT):
        super().__init__(message, run_dir, hint)
        self.signum = int(signum)

    @property
    def exit_code(self):
        return 128 + self.signum
