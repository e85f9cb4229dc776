# Controller preset "paper": the values of the paper's §4 exactly (units SI,
# note §9 / §14.1). At h = 10 ms the controller boundary layer eps_c = 0.02 m/s
# is discretely unstable (h K / eps_c = 25, note §9): expect a +-M_n K relay.
period: 0.01            # h, s (the paper's 10 ms sampling)
nominal:                # Table 1
  mass: [205.9, 228.2, 216.6, 205.9, 205.9, 205.9]          # M_n, kg
  damping: [2372.7, 2566.9, 2501.1, 2438.6, 2438.6, 2504.5]  # C_n, N s/m
  kp_ksv: 13181.6       # K_p K_sv implied by Table 1 (note §1.3), N/m
observer:               # Eq. 15
  k1: 0.12              # m/s
  k2: 2.4               # m/s^2
  alpha1: 3.0           # 1/s
  alpha2: 5.0           # 1/s^2
  eps_o: 0.002          # m
smc:                    # Eq. 24-30
  c: 20.0               # 1/s
  K: 50.0               # m/s^2
  eps_c: 0.02           # m/s
  form: general         # structural choice, not a value: note §4 (set "paper" for Eq. 30 as printed)
fan:                    # Eq. 31-37
  gamma: 0.95
  omega1: 100.0
  omega2: 100.0
  error_scale: 1000.0   # errors in mm, mm/s inside Eq. 37: the paper gives no units (note §6.5, §14.4)
  theta_max: 5000.0     # N, projection bound (note §14.7; not in the paper)
  bell_a: 0.5
  bell_b: 3.278
  bell_centres: [-1.0, 0.0, 1.0]
tdc:
  delay_steps: 1        # L = h
