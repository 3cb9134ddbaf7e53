"""User-facing errors: the CLI prints these as one line and exits non-zero, no traceback."""
from __future__ import annotations


class PropcoverError(Exception):
    """A problem with the user's input (config, files, wiring), not a bug in propcover."""

    exit_code = 2


class ConfigError(PropcoverError):
    """A config value is missing, mistyped or out of range."""


class RegistryError(PropcoverError):
    """Unknown, duplicate or malformed plugin registration."""


class PipelineError(PropcoverError):
    """The pipeline declaration is inconsistent: ports, plugins or cycles."""


class InputError(PropcoverError):
    """A user file (mesh, URDF, instance) is unreadable or invalid."""


class VerificationError(PropcoverError):
    """A result failed independent verification; it must not be presented as a result."""

    exit_code = 3


class Interrupted(KeyboardInterrupt):
    """The run was stopped by a signal (SIGINT from Ctrl-C, or SIGTERM): not an error of the
    input and not a bug. The CLI prints one line ``interrupted`` and exits 128 + the signal
    number; run.json records ``"status": "interrupted"`` and the signal's name."""

    def __init__(self, signal_name: str = "SIGINT", signum: int = 2) -> None:
        super().__init__(signal_name)
        self.signal_name = signal_name
        self.signum = signum


class SafetyTimeExceeded(PropcoverError):
    """A budgeted step (planner query, GTSP search) ran past its wall-clock safety net.

    Budgets (iterations, states checked, trials) decide when such a step stops; the
    safety time only guards against a runaway or a machine far slower than expected.
    A result cut short by it would depend on the load, so the node fails instead and
    nothing is cached.
    """
