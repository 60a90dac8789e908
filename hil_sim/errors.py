"""The one exception hil_sim raises for a run that cannot go on."""

from __future__ import annotations

from auvmpc.simcore import RunStopped


class HilError(RunStopped):
    """A HIL run stopped: dead or wedged firmware, a dropped connection, a bad frame.

    Attributes:
        kind: a short machine-readable cause ("timeout", "firmware_exited",
            "connection", "malformed_slcan", "wrong_frame", "bad_transfer",
            "setup", "bad_input").
        step: the plant step at which it happened (None before the loop).

    The simulation loop (auvmpc.simcore) ends a run on it, keeping the partial log.
    """

    def __init__(self, message: str, kind: str, step: int | None = None):
        super().__init__(message, kind, step)
