"""Sliding mode controllers as Drake systems, and the controller factory.

* :class:`ObserverSmc` - observer-based SMC, Eq. 24-30 and 40 (note §4, §12):
  stateless, algebraic in its inputs.
* :class:`ConventionalSmc` - Eq. 43 as a force (note §5), state x_m[k-1].
* :func:`add_controller` - wires observer, SMC, compensator and
  :class:`~stewart_fapc.blocks.timing.CommandHold` for any configured
  controller/compensator combination and returns named handles.

Timing (see :mod:`stewart_fapc.blocks.timing` for the full design): the
outputs are direct functions of the inputs (and, for the conventional SMC, of
its state x_m[k-1]); every stateful block advances in one periodic discrete
update at offset 0; the command reaches the plant through the hold, which
samples the chain at t_k - lead, so the plant step starting at t_k uses u[k].
Per tick k the chain computes, from x^[k], theta[k], the histories and
x_m(t_k) (note §12): x~1, g1, g2 -> s^, mu -> Psi^ -> u = sat(mu - Psi^) and
mu_eff = u + Psi^; the updates then advance theta, x^ (driven by mu_eff) and
the histories. :class:`stewart_fapc.laws.tick.TickController` is the
per-tick numpy reference the diagram is tested against.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import LeafSystem, System, ValueProducer
from pydrake.systems.primitives import PassThrough

from stewart_fapc.blocks._common import (
    finite_input,
    initial_stroke_vector,
    own_context,
)
from stewart_fapc.blocks.compensators import COMPENSATOR_INPUTS, make_compensator
from stewart_fapc.blocks.observer import SlidingStateObserver
from stewart_fapc.blocks.timing import DEFAULT_LEAD, CommandHold, TickReference
from stewart_fapc.laws.observer import SlidingObserverLaw
from stewart_fapc.laws.smc import (
    ConventionalSmcLaw,
    ObserverSmcLaw,
    apply_compensation,
    force_limits,
    saturate_force,
)
from stewart_fapc.laws.tick import TickController, check_combination

REFERENCE_INPUTS = ("desired_stroke", "desired_rate", "desired_acceleration")


class ObserverSmc(LeafSystem):
    """Observer-based SMC (Eq. 24-30, general or paper form by ``smc.form``) and Eq. 40.

    Ports (size 6 each):
        input  ``desired_stroke``: x_d, m.
        input  ``desired_rate``: x_d', m/s.
        input  ``desired_acceleration``: x_d'', m/s^2.
        input  ``measured_stroke``: x_m, m.
        input  ``stroke_estimate``: x^1, m.
        input  ``rate_estimate``: x^2, m/s.
        input  ``perturbation_estimate``: Psi^ (compensator), N.
        output ``control_force``: u = clip(mu - Psi^, +-force_limit), N (Eq. 40).
        output ``nominal_control``: mu, N (Eq. 30).
        output ``sliding_surface``: s^, m/s (Eq. 25/27).
        output ``observer_drive``: mu_eff = u + Psi^, N (note §12).

    Args:
        params: a ``config.ControlParams`` (``nominal``, ``observer``, ``smc``).
        force_limit: |u| <= force_limit (scalar or (6,)), N; None: no limit.
    """

    def __init__(self, params, force_limit=None):
        super().__init__()
        observer = SlidingObserverLaw.from_params(params.nominal, params.observer)
        self.law = ObserverSmcLaw.from_params(observer, params.smc)
        n = self.num_actuators = observer.num_actuators
        self.force_limit = force_limits(force_limit, n)
        names = REFERENCE_INPUTS + ("measured_stroke", "stroke_estimate", "rate_estimate",
                                    "perturbation_estimate")
        self._inputs = {name: self.DeclareVectorInputPort(name=name, size=n) for name in names}
        self._cache = self.DeclareCacheEntry(
            description="observer SMC tick quantities",
            value_producer=ValueProducer(allocate=lambda: Value[object](None), calc=self._calc),
            prerequisites_of_calc={port.ticket() for port in self._inputs.values()})
        for index, name in enumerate(("control_force", "nominal_control", "sliding_surface",
                                      "observer_drive")):
            self.DeclareVectorOutputPort(
                name=name, size=n, prerequisites_of_calc={self._cache.ticket()},
                calc=lambda context, out, index=index: out.SetFromVector(
                    self._cache.Eval(context)[index]))

    def _calc(self, context, value):
        inputs = {name: finite_input(self, port, context) for name, port in self._inputs.items()}
        smc = self.law.evaluate(inputs["stroke_estimate"], inputs["rate_estimate"],
                                inputs["measured_stroke"], inputs["desired_stroke"],
                                inputs["desired_rate"], inputs["desired_acceleration"])
        u_sat, drive = apply_compensation(smc.nominal_control, inputs["perturbation_estimate"],
                                          self.force_limit)
        value.set_value((u_sat, smc.nominal_control, smc.sliding_surface, drive))


class ConventionalSmc(LeafSystem):
    """Conventional SMC baseline, Eq. 43 as a force (note §5), backward-difference rate.

    Discrete state (6): x_m[k-1], m; updated to x_m[k] at t_k (offset 0).

    Ports (size 6 each):
        input  ``desired_stroke``: x_d, m.
        input  ``desired_rate``: x_d', m/s.
        input  ``desired_acceleration``: x_d'', m/s^2.
        input  ``measured_stroke``: x_m, m.
        output ``control_force``: u, clipped to +-force_limit, N.
        output ``sliding_surface``: s = e' + c e, m/s.

    Args:
        params: a ``config.ControlParams`` (``period``, ``nominal``, ``smc``).
        force_limit: |u| <= force_limit (scalar or (6,)), N; None: no limit.
        initial_stroke: x_m(0) for the default state, m.
    """

    def __init__(self, params, force_limit=None, initial_stroke=None):
        super().__init__()
        self.period = float(params.period)
        self.law = ConventionalSmcLaw.from_params(params.nominal, params.smc, self.period)
        n = self.num_actuators = self.law.num_actuators
        self.force_limit = force_limits(force_limit, n)
        names = REFERENCE_INPUTS + ("measured_stroke",)
        self._inputs = {name: self.DeclareVectorInputPort(name=name, size=n) for name in names}
        self._state = self.DeclareDiscreteState(initial_stroke_vector(initial_stroke, n))
        self.DeclarePeriodicDiscreteUpdateEvent(period_sec=self.period, offset_sec=0.0,
                                                update=self._update)
        self._cache = self.DeclareCacheEntry(
            description="conventional SMC tick quantities",
            value_producer=ValueProducer(allocate=lambda: Value[object](None), calc=self._calc),
            prerequisites_of_calc={self.xd_ticket()} | {port.ticket()
                                                        for port in self._inputs.values()})
        for index, name in enumerate(("control_force", "sliding_surface")):
            self.DeclareVectorOutputPort(
                name=name, size=n, prerequisites_of_calc={self._cache.ticket()},
                calc=lambda context, out, index=index: out.SetFromVector(
                    self._cache.Eval(context)[index]))

    def set_initial_state(self, context, measured_stroke=None) -> None:
        """x_m[-1] = x_m(0) in ``context`` (own or root), m."""
        own_context(self, context).SetDiscreteState(
            initial_stroke_vector(measured_stroke, self.num_actuators))

    def _calc(self, context, value):
        inputs = {name: finite_input(self, port, context) for name, port in self._inputs.items()}
        u, s = self.law.evaluate(inputs["measured_stroke"],
                                 context.get_discrete_state_vector().value(),
                                 inputs["desired_stroke"], inputs["desired_rate"],
                                 inputs["desired_acceleration"])
        value.set_value((saturate_force(u, self.force_limit), s))

    def _update(self, context, discrete_state):
        discrete_state.get_mutable_vector().SetFromVector(
            finite_input(self, self._inputs["measured_stroke"], context))


class DigitalController(LeafSystem):
    """The whole per-tick algorithm in ONE LeafSystem: a fast alternative to the block chain.

    Runs :class:`stewart_fapc.laws.tick.TickController` (the note-§12 reference) in one
    discrete update per tick at t_k - 2 lead (periodic, offset h - 2 lead) and once at
    initialization (tick 0), and HOLDS its results until the next tick. The plant sees
    the same timing as with the block chain and its
    :class:`~stewart_fapc.blocks.timing.CommandHold`: u[k] is computed from x_m(t_k)
    (unchanged on [t_k - 2 lead, t_k] for plant steps > 2 lead) and the tick-k
    reference (h round(t / h) is tick k there), and applied on [t_k, t_{k+1}).
    Why 2 lead and not lead: Drake handles the publish events of a time t before the
    discrete updates of t, so a block that holds tick-k values must update strictly
    before t_k for the loggers at t_k to see them; in the closed loop of
    :mod:`stewart_fapc.diagram` it also runs after the LVDT's sample at t_k - 3 lead. One Python event per tick instead of a chain of five blocks evaluated
    twice: measured 1.5-1.9x less CPU per tick than the chain (0.44 vs 0.85 ms for
    FAPC+RPC with the nominal plant on the development machine), with identical
    numbers (tests/test_equivalence.py).

    Discrete state (one group): [controller states (TickController.get_state());
    held signals in the order of ``signal_names``].

    Ports (size 6 unless noted):
        input  ``measured_stroke``: x_m, m.
        input  ``desired_stroke`` / ``desired_rate`` / ``desired_acceleration``: m, m/s, m/s^2.
        outputs (held tick-k values): ``control_force`` (u[k], N), and for the
        observer SMC ``nominal_control`` (N), ``perturbation_estimate`` (N),
        ``sliding_surface`` (m/s), ``observer_drive`` (N), ``stroke_estimate`` (m),
        ``rate_estimate`` (m/s), ``estimate_error`` (m), the parts' ``*_estimate``
        (N) and, with the FAPC, ``weights`` (54, N); for the conventional SMC
        ``control_force`` and ``sliding_surface``.

    Args: as :func:`add_controller`.
    """

    def __init__(self, params, controller="observer-smc", compensator="fapc+rpc",
                 force_limit=None, fan_ranges=None, lead=DEFAULT_LEAD, initial_stroke=None):
        super().__init__()
        self.controller = TickController(params, controller, compensator, force_limit,
                                         fan_ranges)
        self.period = self.controller.period
        if not 0.0 < 2.0 * lead < self.period:
            raise ValueError(f"lead: must be in (0, {self.period / 2}) s, got {lead}")
        self.lead = float(lead)
        n = self.num_actuators = self.controller.num_actuators
        self._inputs = {name: self.DeclareVectorInputPort(name=name, size=n)
                        for name in ("measured_stroke",) + REFERENCE_INPUTS}
        self.signal_sizes = self.controller.signal_sizes()
        self.signal_names = tuple(self.signal_sizes)
        self._state_size = self.controller.get_state().size
        self._state = self.DeclareDiscreteState(self._initial_vector(initial_stroke))
        self.DeclareInitializationDiscreteUpdateEvent(update=self._run_tick)
        self.DeclarePeriodicDiscreteUpdateEvent(
            period_sec=self.period, offset_sec=self.period - 2.0 * self.lead,
            update=self._run_tick)
        offset = self._state_size
        for name, size in self.signal_sizes.items():
            self.DeclareVectorOutputPort(
                name=name, size=size, prerequisites_of_calc={self.xd_ticket()},
                calc=lambda context, out, start=offset, stop=offset + size: out.SetFromVector(
                    context.get_discrete_state_vector().value()[start:stop]))
            offset += size

    def _initial_vector(self, stroke):
        self.controller.reset(initial_stroke_vector(stroke, self.num_actuators))
        return np.concatenate([self.controller.get_state(),
                               np.zeros(sum(self.signal_sizes.values()))])

    def set_initial_state(self, context, measured_stroke=None) -> None:
        """Initial states from x_m(0) (default 0), at rest, in ``context`` (own or root), m."""
        own_context(self, context).SetDiscreteState(self._initial_vector(measured_stroke))

    def _run_tick(self, context, discrete_state):
        values = {name: finite_input(self, port, context) for name, port in self._inputs.items()}
        state = context.get_discrete_state_vector().value()
        controller = self.controller
        controller.set_state(state[:self._state_size])
        controller.tick = int(round(context.get_time() / self.period))
        try:
            controller.step(values["measured_stroke"], values["desired_stroke"],
                            values["desired_rate"], values["desired_acceleration"])
        except ValueError as error:
            raise RuntimeError(f"{self.get_name()}: {error}") from error
        signals = controller.signals
        discrete_state.get_mutable_vector().SetFromVector(np.concatenate(
            [controller.get_state()] + [np.asarray(signals[name], dtype=float).reshape(-1)
                                        for name in self.signal_names]))


@dataclass
class ControllerHandles:
    """What :func:`add_controller` added: ports to wire and systems to log.

    Wire ``measured_stroke`` (sampled sensor stroke, m) and, unless a
    ``reference`` was given, ``desired_stroke`` / ``desired_rate`` /
    ``desired_acceleration`` (m, m/s, m/s^2); take ``command`` (the held force
    u[k] on [t_k, t_{k+1}), N) to the actuator. ``signals`` maps names
    (control_force, nominal_control, perturbation_estimate, sliding_surface,
    observer_drive, stroke_estimate, rate_estimate, estimate_error,
    fapc_estimate / rpc_estimate / tdc_estimate, weights - those that exist for
    the combination) to output ports to log with
    :func:`~stewart_fapc.blocks.timing.add_tick_logger`.
    """

    controller: str
    compensator: str
    period: float
    measured_stroke: object  # InputPort
    desired_stroke: object  # InputPort
    desired_rate: object  # InputPort
    desired_acceleration: object  # InputPort
    command: object  # OutputPort of the hold (or of the DigitalController)
    smc: object  # ObserverSmc, ConventionalSmc or (fused) DigitalController
    hold: CommandHold | None
    observer: SlidingStateObserver | None = None
    compensator_system: object | None = None
    reference_source: TickReference | None = None
    signals: dict = field(default_factory=dict)

    def stateful_systems(self):
        return [system for system in (self.observer, self.compensator_system, self.smc)
                if system is not None and hasattr(system, "set_initial_state")]

    def set_initial_state(self, root_context, measured_stroke=None) -> None:
        """Initial states from x_m(0) (default 0), at rest, in the ROOT context (note §14.16)."""
        for system in self.stateful_systems():
            system.set_initial_state(system.GetMyMutableContextFromRoot(root_context),
                                     measured_stroke)


def add_controller(builder, control_params, controller="observer-smc", compensator="fapc+rpc",
                   force_limit=None, fan_ranges=None, *, reference=None, lead=DEFAULT_LEAD,
                   initial_stroke=None, name="controller", fused=False) -> ControllerHandles:
    """Add a complete digital controller to ``builder``.

    Args:
        builder: a ``DiagramBuilder``.
        control_params: a ``config.ControlParams`` (one preset).
        controller: "observer-smc" or "conventional-smc".
        compensator: one of ``config.COMPENSATORS`` ("none" for the conventional SMC),
            or a user's compensator: a System with the common compensator ports
            (:data:`~stewart_fapc.blocks.compensators.COMPENSATOR_INPUTS` in,
            ``perturbation_estimate`` out, size 6 each; observer SMC, block chain only).
            Its ``perturbation_estimate`` must not depend directly on ``control_force``
            or ``nominal_control`` (algebraic loop); a ``set_initial_state(context,
            measured_stroke)`` method, if it has one, is called like the built-in ones'.
        force_limit: |u| <= force_limit, e.g. K_sv * valve_limit (scalar or (6,)), N;
            None: no limit. The observer is driven with the saturated command.
        fan_ranges: (X1 m, X2 m/s) where the preset's fan ranges are None (note §14.6).
        reference: optional ``reference(t) -> (xd, vd, ad)``; when given, a
            :class:`TickReference` is added and wired (the desired_* handles are
            then already connected).
        lead: the hold samples at t_k - lead, s (< any plant step).
        initial_stroke: x_m(0) for the default states, m.
        name: prefix of the added systems' names.
        fused: add one :class:`DigitalController` instead of the block chain (same
            timing, same numbers, same handles and signal names; about 2x cheaper).

    Returns:
        :class:`ControllerHandles`.
    """
    period = float(control_params.period)
    n = len(control_params.nominal.mass)
    custom = None if isinstance(compensator, str) else compensator
    if custom is not None:
        compensator = _check_custom_compensator(custom, controller, fused, n)
    else:
        check_combination(controller, compensator)
    if fused:
        return _add_fused_controller(builder, control_params, controller, compensator,
                                     force_limit, fan_ranges, reference, lead, initial_stroke,
                                     name)
    measured = builder.AddNamedSystem(f"{name}_measured_stroke", PassThrough(n))
    hold = builder.AddNamedSystem(f"{name}_hold", CommandHold(period, lead, n))
    signals = {}
    observer = compensator_system = None
    if controller == "conventional-smc":
        smc = builder.AddNamedSystem(
            f"{name}_conventional_smc",
            ConventionalSmc(control_params, force_limit, initial_stroke))
        builder.Connect(measured.get_output_port(), smc.GetInputPort("measured_stroke"))
        signals.update({key: smc.GetOutputPort(key)
                        for key in ("control_force", "sliding_surface")})
    else:
        observer = builder.AddNamedSystem(f"{name}_observer",
                                          SlidingStateObserver(control_params, initial_stroke))
        smc = builder.AddNamedSystem(f"{name}_observer_smc", ObserverSmc(control_params,
                                                                          force_limit))
        compensator_system = builder.AddNamedSystem(
            f"{name}_compensator", custom if custom is not None else
            make_compensator(compensator, control_params, fan_ranges, initial_stroke))
        for system in (observer, smc, compensator_system):
            builder.Connect(measured.get_output_port(), system.GetInputPort("measured_stroke"))
        for port in ("stroke_estimate", "rate_estimate"):
            builder.Connect(observer.GetOutputPort(port), smc.GetInputPort(port))
            builder.Connect(observer.GetOutputPort(port), compensator_system.GetInputPort(port))
        builder.Connect(compensator_system.GetOutputPort("perturbation_estimate"),
                        smc.GetInputPort("perturbation_estimate"))
        for port in ("control_force", "nominal_control"):
            builder.Connect(smc.GetOutputPort(port), compensator_system.GetInputPort(port))
        builder.Connect(smc.GetOutputPort("observer_drive"),
                        observer.GetInputPort("observer_drive"))
        for key in ("control_force", "nominal_control", "sliding_surface", "observer_drive"):
            signals[key] = smc.GetOutputPort(key)
        for key in ("stroke_estimate", "rate_estimate", "estimate_error"):
            signals[key] = observer.GetOutputPort(key)
        signals["perturbation_estimate"] = compensator_system.GetOutputPort(
            "perturbation_estimate")
        for part in (() if custom is not None else check_combination(controller, compensator)):
            key = "tdc" if part.startswith("tdc") else part
            port_name = f"{part}_estimate"
            signals[f"{key}_estimate"] = (compensator_system.GetOutputPort(port_name)
                                          if compensator_system.HasOutputPort(port_name)
                                          else signals["perturbation_estimate"])
        if compensator_system.HasOutputPort("weights"):
            signals["weights"] = compensator_system.GetOutputPort("weights")
    builder.Connect(smc.GetOutputPort("control_force"), hold.get_input_port())
    source = None
    if reference is not None:
        source = builder.AddNamedSystem(f"{name}_reference", TickReference(reference, period, n))
        for port in REFERENCE_INPUTS:
            builder.Connect(source.GetOutputPort(port), smc.GetInputPort(port))
    return ControllerHandles(
        controller=controller, compensator=compensator, period=period,
        measured_stroke=measured.get_input_port(),
        desired_stroke=smc.GetInputPort("desired_stroke"),
        desired_rate=smc.GetInputPort("desired_rate"),
        desired_acceleration=smc.GetInputPort("desired_acceleration"),
        command=hold.get_output_port(), smc=smc, hold=hold, observer=observer,
        compensator_system=compensator_system, reference_source=source, signals=signals)


def _check_custom_compensator(system, controller, fused, n) -> str:
    """Check a user's compensator System (see :func:`add_controller`); returns its name."""
    if not isinstance(system, System):
        raise TypeError(f"compensator: expected a name or a Drake System with the common "
                        f"compensator ports, got {type(system).__name__}")
    label = system.get_name() or type(system).__name__
    if controller != "observer-smc":
        raise ValueError(f"compensator {label!r}: a compensator System needs the observer "
                         f"SMC, got controller {controller!r}")
    if fused:
        raise ValueError(f"compensator {label!r}: a compensator System needs the block "
                         "chain (fused=False)")
    for port_name, has, get in (
            [(p, system.HasInputPort, system.GetInputPort) for p in COMPENSATOR_INPUTS]
            + [("perturbation_estimate", system.HasOutputPort, system.GetOutputPort)]):
        if not has(port_name):
            raise ValueError(f"compensator {label!r}: missing port {port_name!r}; a "
                             f"compensator needs inputs {list(COMPENSATOR_INPUTS)} and the "
                             "output 'perturbation_estimate'")
        if get(port_name).size() != n:
            raise ValueError(f"compensator {label!r}: port {port_name!r} has size "
                             f"{get(port_name).size()}, expected {n}")
    return label


def _add_fused_controller(builder, params, controller, compensator, force_limit, fan_ranges,
                          reference, lead, initial_stroke, name) -> ControllerHandles:
    block = builder.AddNamedSystem(f"{name}_digital_controller", DigitalController(
        params, controller, compensator, force_limit, fan_ranges, lead, initial_stroke))
    source = None
    if reference is not None:
        source = builder.AddNamedSystem(f"{name}_reference",
                                        TickReference(reference, block.period,
                                                      block.num_actuators))
        for port in REFERENCE_INPUTS:
            builder.Connect(source.GetOutputPort(port), block.GetInputPort(port))
    return ControllerHandles(
        controller=controller, compensator=compensator, period=block.period,
        measured_stroke=block.GetInputPort("measured_stroke"),
        desired_stroke=block.GetInputPort("desired_stroke"),
        desired_rate=block.GetInputPort("desired_rate"),
        desired_acceleration=block.GetInputPort("desired_acceleration"),
        command=block.GetOutputPort("control_force"), smc=block, hold=None,
        reference_source=source,
        signals={key: block.GetOutputPort(key) for key in block.signal_names})


__all__ = ["DigitalController", "ObserverSmc", "ConventionalSmc", "ControllerHandles",
           "add_controller"]
