# The robustness study (data/studies/robustness.yaml, full form) of the preset robust alone:
# `stewart-fapc robustness --study docs/studies/robustness-payload-estimate.yaml --out DIR`.
# The shipped robustness study: `stewart-fapc robustness --out DIR [--quick]`.
# Schema: stewart_fapc.studies.robustness.spec (units in each field's comment there).
#
# Design: one factor at a time (OFAT) around the centre below, for every scheme,
# at 10 s (the length the reproduction judges its claims on) and 60 s (a user runs
# a simulator for minutes). The full grid of these levels is 5 x 3 x 3 x 2 x 2 = 180
# points (x 2 actuator laws x 14 schemes x 2 durations: thousands of runs, hours on 2
# cores with MuJoCo); OFAT has 1 + 4 + 2 + 2 + 1 + 1 + 1 = 12 points: 12 x 20 runs (14
# schemes, 3 of them with 3-run ensembles) x 2 durations = 480 runs, and the hold (10,
# 60, 120 s) and the braking drive (60 s) at the centre point: 80 more, 560 runs. It
# shows each factor's effect alone, not their interactions: set design: grid in a copy
# of this file for those.
#
# The centre is the reproduction's `simulation` scenario (the paper's §4
# simulation: 500 kg, the nominal model of Table 1, ideal LVDT, 10 V valves, no
# extra delay), so the centre runs are the ablation's runs on the MuJoCo plant.
scenario: default
engine: mujoco
design: ofat
durations: [10.0, 60.0]
seeds: 1
# A scheme is a controller, its compensator and optionally a preset and control options
# (the base scenario's preset, `default`, when none is given). The relay schemes (chattering
# at +-M_n K every tick: the TDC, the paper preset) are chaotic: each of their runs is
# repeated from the initial pose moved by +-1 nm in heave (`ensemble`), and the tables
# give the min-max over the three runs (robustness_targets).
schemes:
  # presets/robust.yaml: the envelope tuning's ARC gains with the feedforward, the predictor
  # and the online payload estimate (docs/payload_estimate.md).
  - {controller: arc, compensator: none, preset: robust}
# The reference factor: the first is the centre (every factor's OFAT line runs on it);
# the others run at the centre point of every factor, for their own durations.
references:
  - {name: sine, source: scenario}          # the default scenario's sum of sines
  # At rest at home (the default scenario with no sine terms): the FAN must not drift
  # while holding still (issue 18), also over 120 s.
  - {name: hold, source: hold, durations: [10.0, 60.0, 120.0]}
  # The braking drive (scenario washout-braking: 0.3 g for 4 s from t = 1 s through the
  # classical washout), held for 60 s: the washout's return to neutral and rest.
  - {name: braking, source: washout-braking, durations: [60.0]}
  # The fast return to neutral (scenario fast-return: a braking cue's pose, 0.15 m surge and
  # 0.2 rad pitch, back to neutral along a quintic over 0.39 s, the live watchdog's wash-out,
  # then at rest): a fast but feasible move, held to the point target (target: point).
  - {name: return, source: fast-return, durations: [6.0], target: point}
factors:
  # The payload (cockpit), kg; its moments scale with its mass (derived factor payload).
  # 0 kg: the bare platform (the 150 kg frame). The controller's nominal model stays.
  - field: payload
    levels: [0, 250, 500, 750, 1000]
    centre: 500
    label: payload (kg)
  # M_n and C_n of the controller's nominal model (Table 1) times this factor, -.
  - field: nominal_scale
    levels: [0.5, 1.0, 1.5]
    centre: 1.0
    label: nominal model scale (M_n, C_n x)
  # LVDT stroke noise, standard deviation, m (experiment-like: 10 um).
  - field: sensors.stroke_noise
    levels: [0.0, 1.0e-05, 3.0e-05]
    centre: 0.0
    label: LVDT noise (µm)
    display_scale: 1.0e+06
  # Servo-valve command limit |U_A|, V (5 V: half the force, 15 kN per leg).
  - field: actuator.valve_limit
    levels: [10.0, 5.0]
    centre: 10.0
    label: valve limit (V)
  # Measurement delay added, whole 10 ms control ticks.
  - field: extra_delay_ticks
    levels: [0, 1]
    centre: 0
    label: extra delay (10 ms ticks)
  # The actuator law: Eq. 5 or the nonlinear servo valve (square-root orifices, oil
  # compressibility, spool dynamics; the scenario experiment-hydraulic's valve), which the
  # controllers' linear nominal model knows nothing of. The plant then runs at the servo
  # valve's default step and integrator (config.schema.DEFAULT_TIME_STEPS).
  - field: servo_valve
    levels: [0, 1]
    centre: 0
    label: servo valve (0 Eq. 5, 1 servo valve)
# --quick: the same 12 OFAT points at 10 s only, and the hold at 10 s: 260 runs.
quick:
  durations: [10.0]
  # The hold at 10 s only, no braking drive (a 60 s run): the long references are the full
  # form's.
  references: {hold: [10.0], braking: []}
