"""Sensor and converter models of the digital loop (experiment-like scenario).

``StrokeSensor``: LVDT stroke measurement with white noise and quantisation.
The noise of tick k (t_k = k h) is drawn from a generator seeded with
(seed, k), so the measurement is a pure function of the tick: every
evaluation within one tick (the command hold's sample, the controller
updates, the loggers) sees the same value, and runs are repeatable.

``ValveDriver``: force command u (N) to valve voltage U_A = u / K_sv (V),
quantised to the DAC step. Saturation is the actuator's (hydraulics).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from stewart_fapc.config import NUM_LEGS, SensorConfig


def quantise(value: np.ndarray, step: float) -> np.ndarray:
    """Round to the nearest multiple of ``step`` (no-op for step 0)."""
    return value if step <= 0 else step * np.round(value / step)


class StrokeSensor(LeafSystem):
    """LVDT model.

    Input ``true_stroke`` (6, m); output ``measured_stroke`` (6, m) =
    quantise(x + n_k, resolution), n_k ~ N(0, stroke_noise^2) for the tick
    k = round(t / period).
    """

    def __init__(self, sensors: SensorConfig, period: float):
        super().__init__()
        self._sensors = sensors
        self._period = float(period)
        self._cache = (-1, np.zeros(NUM_LEGS))
        self._true_port = self.DeclareVectorInputPort(name="true_stroke", size=NUM_LEGS)
        self.DeclareVectorOutputPort(name="measured_stroke", size=NUM_LEGS, calc=self._calc)

    def noise(self, tick: int) -> np.ndarray:
        """The noise sample (m) of a tick."""
        if self._sensors.stroke_noise <= 0:
            return np.zeros(NUM_LEGS)
        if self._cache[0] != tick:
            rng = np.random.default_rng([int(self._sensors.seed), int(tick)])
            self._cache = (tick, self._sensors.stroke_noise * rng.standard_normal(NUM_LEGS))
        return self._cache[1]

    def _calc(self, context, output: BasicVector) -> None:
        tick = int(round(context.get_time() / self._period))
        x = self._true_port.Eval(context) + self.noise(tick)
        output.SetFromVector(quantise(x, self._sensors.stroke_resolution))


class ValveDriver(LeafSystem):
    """DAC: input ``control_force`` (6, N); output ``valve_command`` (6, V) =
    quantise(u / spool_constant, dac_resolution)."""

    def __init__(self, spool_constant: float, dac_resolution: float = 0.0):
        super().__init__()
        self._gain = 1.0 / float(spool_constant)
        self._step = float(dac_resolution)
        self._force_port = self.DeclareVectorInputPort(name="control_force", size=NUM_LEGS)
        self.DeclareVectorOutputPort(name="valve_command", size=NUM_LEGS, calc=self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        output.SetFromVector(quantise(self._gain * self._force_port.Eval(context), self._step))


class PoseFromStrokes(LeafSystem):
    """Platform pose from measured strokes by forward kinematics (note §2.4).

    Input ``measured_stroke`` (6, m from mid-stroke); output ``measured_pose``
    (6: m, m, m, rad, rad, rad, Bryant). Newton-Raphson warm-started from the
    previous solution (a monitoring signal: the controllers work in actuator
    space and do not need it).
    """

    def __init__(self, geometry):
        super().__init__()
        from stewart_fapc import kinematics

        self._kinematics = kinematics
        self._geometry = geometry
        self._home_lengths = kinematics.home_lengths(geometry)
        self._guess = kinematics.home_pose(geometry)
        self._stroke_port = self.DeclareVectorInputPort(name="measured_stroke", size=NUM_LEGS)
        self.DeclareVectorOutputPort(name="measured_pose", size=6, calc=self._calc)

    def _calc(self, context, output: BasicVector) -> None:
        lengths = self._home_lengths + self._stroke_port.Eval(context)
        try:
            pose = self._kinematics.forward_kinematics(lengths, self._geometry, self._guess)
        except self._kinematics.KinematicsError:
            pose = self._kinematics.forward_kinematics(lengths, self._geometry)  # cold start
        self._guess = pose
        output.SetFromVector(pose)
