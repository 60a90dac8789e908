"""The eight simulated ESCs: DroneCAN nodes 20..27 that report what their
rotors do (uavcan.equipment.esc.Status: rpm, current, voltage, temperature)
and their node health (uavcan.protocol.NodeStatus), on the simulation clock.

The rotor states come from :class:`auvmpc.thrusters.Thrusters` (the same
chain the SIL thruster option uses, with the scenario's thruster faults: a dead
rotor stops and its ESC counts errors, a stuck one turns at its stuck command,
a weak one draws the current of its smaller thrust); the electrical figures
from :class:`auvmpc.thrusters.EscModel`.
"""

from __future__ import annotations

import math

from auvmpc.thrusters import NTHR, EscModel, Thrusters

from .canbus import (
    ESC_NODE_BASE,
    ESC_STATUS,
    NODE_STATUS,
    PRIORITY_ESC_STATUS,
    PRIORITY_NODE_STATUS,
    CanEndpoint,
)


class EscBank:
    """Publishes esc.Status of every ESC every 1/status_hz and NodeStatus at 1 Hz (simulated time)."""

    def __init__(self, bus: CanEndpoint, thrusters: Thrusters, status_hz: float = 5.0,
                 model: EscModel | None = None):
        if not (math.isfinite(status_hz) and status_hz >= 0):
            raise ValueError(f"ESC status rate: expected a number >= 0 Hz, got {status_hz!r}")
        self.bus = bus
        self.thr = thrusters
        self.model = model or EscModel()
        self.period = 1.0 / status_hz if status_hz > 0 else math.inf
        self.next_status = 0.0
        self.next_node = 0.0
        self.last_voltage = self.model.bus_voltage
        self.last_current = [0.0] * NTHR
        # one message object per ESC, updated in place: building a dronecan message costs
        # four times as much as setting its fields
        self._status_msgs = [ESC_STATUS(error_count=0, temperature=self.model.temperature, esc_index=i)
                             for i in range(NTHR)]
        self._node_msgs = [NODE_STATUS(health=0, mode=0, sub_mode=0, vendor_specific_status_code=i)
                           for i in range(NTHR)]

    def poll(self, t: float) -> None:
        """Send what is due at simulation time t (all of it in one write to the stream)."""
        status_due = t + 1e-9 >= self.next_status
        node_due = t + 1e-9 >= self.next_node
        if not (status_due or node_due):
            return
        with self.bus.batched():
            if status_due:
                self.next_status += self.period
                self._status()
            if node_due:
                self.next_node += 1.0
                for i, msg in enumerate(self._node_msgs):
                    msg.uptime_sec = int(t)
                    self.bus.publish(msg, ESC_NODE_BASE + i, PRIORITY_NODE_STATUS)
                    self.bus.stats.esc_node_status_tx += 1

    def _status(self) -> None:
        thr = self.thr
        rpm, current, volts = self.model.report(thr.state, thr.thrust, thr.cmd_max, thr.thrust_fwd_max,
                                                thr.thrust_rev_max)
        self.last_voltage = volts
        self.last_current = [float(c) for c in current]
        errors = thr.error_counts
        for i, msg in enumerate(self._status_msgs):
            msg.error_count = int(errors[i])  # a stalled (dead) motor counts errors (auvmpc.thrusters.Fault)
            msg.voltage = volts
            msg.current = float(current[i])
            msg.rpm = int(rpm[i])
            msg.power_rating_pct = min(127, round(100 * abs(float(thr.state[i])) / thr.cmd_max))
            self.bus.publish(msg, ESC_NODE_BASE + i, PRIORITY_ESC_STATUS)
            self.bus.stats.esc_status_tx += 1
