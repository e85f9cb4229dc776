# Controller preset "robust" (issue 18): the ARC gains of the envelope tuning's winner, scheme 'arc'
# (arc + none), with issue 18's inverse-dynamics feedforward (at the nominal 500 kg payload), the
# delay predictor and the online payload estimate feeding the feedforward switched on; the estimate's
# time constant by the design rule tau = 10 / arc.k1 (stewart_fapc.studies.tuning.schemes.
# PAYLOAD_SEPARATION: a decade slower than the ARC's error dynamics) and its update normalised by
# the reference's acceleration (a_n = g / 10, issue 21's fast return). No field was tuned for these
# options: the gains below are the 'arc' tuning's trial #11 as confirmed without them. With them the
# scheme meets issue 18's targets at every point of the robustness study at 10 s and 60 s
# (docs/payload_estimate.md, docs/robustness_payload_estimate.md); without them (the preset as
# tuned) it missed the payload 1000 kg corner (peak 12.8 mm) and nominal model x 0.5 (peak 6.9 mm).
# The tuning that chose the gains, as it was run:
# The 'arc' scheme was the winner of the envelope tuning,
# chosen by stewart_fapc.studies.tuning.envelope_confirmation.compare over the schemes fapc+rpc, conventional-smc, fapc+rpc-robust, adrc, arc, each with the same first 16 trials (seed 0)
# and its best trials confirmed on 60 s runs at every corner of the envelope (docs/envelope_tuning.md). The others' best of their first 16 trials:
# fapc+rpc-robust: confirmed J_env 36.55 mm, worst peak 34.22 mm, 0 failed corners; fapc+rpc: confirmed J_env 61.4 mm, worst peak 45.75 mm, 0 failed corners; conventional-smc: confirmed J_env 104.84 mm, worst peak 37.48 mm, 0 failed corners; adrc: confirmed J_env None mm, worst peak 161.4 mm, 1 failed corners;
# The lines below, down to the first field, say how this preset was made (its tuning command, seed and trials).
# Controller preset confirmed by the envelope tuning (arc: arc + none).
# Command: stewart-fapc tune --scenario default --out /tmp/envt/runs/arc --trials 16 --scheme arc --set envelope --engine mujoco --duration 10 --seed 0 --lambda 0.01 --peak-limit 5
# Trial #11: J_env = 2.328 mm over 10 s runs (worst: extra delay 1 tick), worst peak 12.81 mm (payload 1000 kg); over the 5 mm peak limit.
# Confirmed on 60 s runs at every corner of envelope: 0 failed, J_env = 1.844 mm (extra delay 1 tick), worst peak 12.81 mm (payload 1000 kg).
# Every field not marked TUNED is the base preset's ('default'), but for feedforward, delay_compensation
# and payload_estimate (switched on afterwards, see the top).
period: 0.01  # h, s: the paper's 10 ms sampling (TMS320C31)
nominal:  # Table 1, per actuator (Eq. 7/11)
  mass: [205.9, 228.2, 216.6, 205.9, 205.9, 205.9]  # M_n, kg
  damping: [2372.7, 2566.9, 2501.1, 2438.6, 2438.6, 2504.5]  # C_n, N s/m
  kp_ksv: 13181.6  # K_p K_sv implied by Table 1 (Eq. 10, note §1.3), N/m
observer:  # Eq. 15 (printed a1, a2 are alpha1, alpha2)
  k1: 0.12  # m/s
  k2: 2.4  # m/s^2; Eq. 19 capacity M_n k2
  alpha1: 3.0  # 1/s
  alpha2: 5.0  # 1/s^2
  eps_o: 0.002  # m, observer boundary layer
smc:  # Eq. 24-30
  c: 20.0  # 1/s, sliding surface slope
  K: 50.0  # m/s^2, switching gain
  eps_c: 0.5  # m/s, controller boundary layer
  form: general  # note §4 g-form (general) or Eq. 30 as printed (paper)
fan:  # Eq. 31-37, 41-42
  gamma: 0.95  # Eq. 37 adaptation rate
  omega1: 100.0  # Eq. 37, weight on x~1
  omega2: 100.0  # Eq. 37, weight on x~2
  error_scale: 1000.0  # errors in mm, mm/s inside Eq. 37 (note §6.5, §14.4)
  theta_max: 5000.0  # N, projection bound |theta_r| <= theta_max (note §14.7)
  bell_a: 0.5  # Eq. 41-42
  bell_b: 3.278  # Eq. 41-42
  bell_centres: [-1.0, 0.0, 1.0]  # Eq. 41-42
  stroke_range: 0.25  # X1, m: FAN input normalisation (note §14.6)
  rate_range: 0.5  # X2, m/s: FAN input normalisation (note §14.6)
  projection: box
  leakage: none
  sigma: 0.0
  dead_zone: 0.0
  dead_zone_rate: 0.0
tdc:  # Eq. 44 baseline with u(t - L) (note §8)
  delay_steps: 1  # L = delay_steps * h
adrc:
  observer_bandwidth: 100.0
  controller_bandwidth: 25.0
  b0_scale: 0.8
arc:
  k1: 52.934761624632905  # TUNED: searched
  ks1: 1024.7191781885583  # TUNED: searched
  epsilon: 4650.01983995282  # TUNED: searched
  delta: 1553.1692583328963  # TUNED: searched
  adaptation_rates: [3241.922324645237, 16209.611623226187, 4862.883486967856]  # TUNED: searched: arc.adaptation_scale x its defaults
  mass_bounds: [0.5, 3.0]
  damping_bounds: [0.25, 2.0]
  disturbance_bound: 3000.0
feedforward: inverse-dynamics  # issue 18: u_ff of the nominal model (control.laws.feedforward)
feedforward_model:
  payload_mass: 500.0
  payload_com_height: 0.45
  payload_inertia: [110.0, 110.0, 140.0]
  scale: 1.0
delay_compensation: predictor  # issue 18: Smith-type predictor over sensors.delay_ticks
predictor:
  drive_time_constant: 0.1
payload_estimate:  # control.laws.payload_estimate: m^ feeds u_ff (projection onto mass_bounds)
  method: gradient
  time_constant: 0.18891177919929564  # tau, s: design rule 10 / arc.k1
  mass_bounds: [0.0, 2500.0]  # kg
  # a_n, m/s^2: the update normalised by 1 + (max |x_d''| / a_n)^2, a_n = g / 10 (design rule,
  # not tuned: at full rate only where the regressor is the payload's weight); without it a
  # 0.39 s return to neutral moved m^ from 500 to 579 kg (docs/payload_estimate.md).
  acceleration_scale: 0.981
