"""The library's exceptions; the CLI alone maps them to exit codes.

Library code raises, it never prints or exits.
"""


class SphsweError(Exception):
    """Anything that stops sphswe; exit code 1."""

    exit_code = 1


class InputError(SphsweError):
    """Invalid scenario, option or path; exit code 2. The message names the key or value."""

    exit_code = 2


class UnstableRunError(SphsweError):
    """The run became numerically unstable and was stopped; exit code 3."""

    exit_code = 3

    def __init__(self, message, run_dir=None):
        super().__init__(message)
        self.run_dir = run_dir


class InterruptedRun(SphsweError):
    """The run was interrupted (Ctrl-C); exit code 130."""

    exit_code = 130

    def __init__(self, message, run_dir=None):
        super().__init__(message)
        self.run_dir = run_dir
