# The fast return to neutral (the live watchdog's wash-out, offline): the platform rises
# slowly (quintic over 1.5 s) to a braking cue's pose, 0.15 m surge and 0.2 rad pitch,
# holds it, and from t = 2.5 s returns to neutral along a quintic over 0.39 s (the live
# supervisor's return_time; peak leg accelerations 5.4 m/s^2), then holds at home.
# The pose table is stewart_fapc.loop.fast_return's (data/poses/fast-return.csv).
# The controller is the default scenario's (the paper's scheme, preset default), which loses
# the loop on this move (92 mm: its sliding observer leaves its layer); the ARC scheme of the
# scenario robust stays within 3.3 mm (docs/robustness_study.md, "A fast return to neutral").
# The robustness study takes only this reference (references: return).
reference: !CsvPoseReference
  path: ../poses/fast-return.csv  # relative to this file
  hold_last: true
duration: 6.0
