"""The telemetry receiver: the diagram's input edge, one job (receive and validate).

:class:`TelemetryReceiver` reads every waiting datagram from a non-blocking UDP
socket once per control tick (a periodic discrete update at t_k + ``offset``,
just after the tick starts, so the washout's steps of the tick see it), passes
each through the strict :class:`~stewart_fapc.live.packets.StreamParser`
(format, CRC, finite, in range, in order, not replayed) and holds the newest
valid sample. A rejected datagram never changes the state: it is only counted.
"""

from __future__ import annotations

import time

import numpy as np

from stewart_fapc.live.endpoints import UdpEndpoint
from stewart_fapc.live.packets import TELEMETRY, StreamParser
from stewart_fapc.systems import LeafSystem

NEVER = -1e30  # s, "no valid packet yet" as a last-valid time (finite, for Drake's state)
STATE_SIZE = 9  # [f (3), omega (3), last valid time, sequence, packet time]


class TelemetryReceiver(LeafSystem):
    """Latest valid telemetry sample from a UDP socket.

    Output ports:

    * ``specific_force`` (3, m/s^2): f of the newest valid packet (g e_z before any);
    * ``angular_rate`` (3, rad/s): omega of the newest valid packet (0 before any);
    * ``telemetry_age`` (1, s): diagram time since that packet was received, i.e. since
      the poll that read it (its event time plus ``stamp_lead``; about 1e30 before any);
    * ``telemetry_sequence`` (1): its sequence number (-1 before any).

    ``endpoint``: a :class:`~stewart_fapc.live.endpoints.UdpEndpoint` (this block
    reads it; the caller opens and closes it). ``arrivals`` lists (sequence,
    time.perf_counter_ns() when read) of every accepted packet; ``parser.counts``
    the accepted and rejected datagrams by reason (``peer`` for another sender
    when the endpoint has a peer).
    """

    __slots__ = ()

    def __init__(self, endpoint: UdpEndpoint, period: float, offset: float = 1e-5,
                 gravity: float = 9.81, limits=None, max_per_tick: int = 1000,
                 stamp_lead: float = 0.0):
        super().__init__()
        if not 0.0 <= offset < period:
            raise ValueError(f"offset: must be in [0, {period}) s, got {offset}")
        if not 0.0 <= stamp_lead < period:
            raise ValueError(f"stamp_lead: must be in [0, {period}) s, got {stamp_lead}")
        self.endpoint, self.period, self.offset = endpoint, float(period), float(offset)
        self.stamp_lead = float(stamp_lead)
        self.parser = StreamParser(TELEMETRY, limits)
        self.arrivals = []
        self.max_per_tick = int(max_per_tick)
        self.gravity = float(gravity)
        self._state = self.DeclareDiscreteState(self.initial_vector())
        # Copies of the held sample's parts, each behind a state output port (no Python when
        # read); only the age, which depends on the time, is computed.
        initial = self.initial_vector()
        self._force = self.DeclareDiscreteState(initial[0:3])
        self._rate = self.DeclareDiscreteState(initial[3:6])
        self._sequence = self.DeclareDiscreteState(initial[7:8])
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self.period, offset_sec=self.offset,
                                                update=self._poll)
        self.DeclareStateOutputPort("specific_force", self._force)
        self.DeclareStateOutputPort("angular_rate", self._rate)
        self.DeclareVectorOutputPort("telemetry_age", 1, self._calc_age,
                                     prerequisites_of_calc={self.xd_ticket(), self.time_ticket()})
        self.DeclareStateOutputPort("telemetry_sequence", self._sequence)

    def initial_vector(self) -> np.ndarray:
        """The output before any valid packet: rest (f_z = g), no rates, never received."""
        return np.array([0.0, 0.0, self.gravity, 0.0, 0.0, 0.0, NEVER, -1.0, 0.0])

    def _poll(self, context, discrete_state) -> None:
        endpoint, parser = self.endpoint, self.parser
        foreign = endpoint.foreign
        datagrams = endpoint.receive(self.max_per_tick)
        for _ in range(endpoint.foreign - foreign):
            parser.reject("peer")
        latest = None
        for datagram, _sender in datagrams:
            packet = parser.accept(datagram)
            if packet is not None:
                latest = packet
                self.arrivals.append((packet.sequence, time.perf_counter_ns()))
        if latest is not None:
            vector = np.empty(STATE_SIZE)
            vector[:6] = latest.values
            vector[6] = context.get_time() + self.stamp_lead
            vector[7] = latest.sequence
            vector[8] = latest.time
            put = discrete_state.set_value
            put(self._state, vector)
            put(self._force, vector[0:3])
            put(self._rate, vector[3:6])
            put(self._sequence, vector[7:8])

    def _calc_age(self, context, output) -> None:
        output.SetAtIndex(0, context.get_time()
                          - context.get_discrete_state(self._state).value()[6])


__all__ = ["NEVER", "TelemetryReceiver"]
