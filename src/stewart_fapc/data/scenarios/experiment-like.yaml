# Scenario "experiment-like": the default (simulation) scenario with the
# non-idealities of the paper's experiment (§4: TMS320C31 DSP at 10 ms,
# LVDT stroke sensors, D/A converter driving servo valves). The paper gives no
# converter or sensor figures: the values below are assumptions, each with
# its reason.
sensors:
  # LVDT + 16-bit ADC over the 0.5 m stroke: 0.5 m / 2^16 = 7.63 um per count.
  stroke_resolution: 7.63e-06   # m
  # LVDT electrical noise of about 1.3 counts rms (10 um): typical of an
  # industrial LVDT conditioner at a 50 Hz bandwidth (assumed).
  stroke_noise: 1.0e-05         # m
  # 12-bit DAC over +-10 V: 20 V / 2^12 = 4.88 mV per count.
  dac_resolution: 0.0048828125  # V
  seed: 1
actuator:
  # Servo-valve command limit (the default too): saturation is active.
  valve_limit: 10.0             # V
  # Seal friction of a hydraulic cylinder, about 150 N (note §14.13).
  coulomb_friction: 150.0       # N
controller: observer-smc
compensator: fapc+rpc
preset: default
