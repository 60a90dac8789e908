"""hil_sim: hardware-in-the-loop simulation of the auvmpc firmware.

The firmware runs as a separate process (the POSIX build, or the Cortex-M4F
ELF under QEMU); hil_sim plays the vehicle (the host package's plant), the
navigation system (ODOMETRY, and the water current when a scenario tells it)
and the eight ESCs (DroneCAN over SLCAN), in lockstep: one plant step, one
ODOMETRY, one RawCommand. docs/hil.md. The targets (how each is built and
started) are one table, hil_sim.targets.

    python -m hil_sim --target posix --scenario paper-current --json out.json
"""

from .errors import HilError
from .runner import HilConfig, HilResult, run

__all__ = ["HilConfig", "HilError", "HilResult", "run"]
