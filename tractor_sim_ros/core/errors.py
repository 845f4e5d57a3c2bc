"""Errors that reach the user as one clear line (the CLI turns them into exit code 2)."""


class ConfigError(ValueError):
    """Bad input: names the file, the key and the value, and says what is allowed.

    Raised at load time (parameter files, scenarios, CSV tables, ``--set`` overrides), never
    in the hot path. ``str(err)`` is the line shown to the user.
    """

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None):
        self.file = file
        self.key = key
        parts = [p for p in (file, key) if p]
        prefix = ": ".join(parts)
        super().__init__(f"{prefix}: {message}" if prefix else message)


class SimulationError(RuntimeError):
    """A run that cannot go on (e.g. the engine left its speed envelope: stall or overspeed).

    The message says what, where and when (simulated time); the CLI prints it as one line and
    exits with code 1.
    """
