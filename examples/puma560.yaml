# PUMA 560 test task of the paper, Section 6: knots from Table 4, limits from Table 5,
# and the SQP optimum of Section 6.1 (T = 9.0971 s), which reproduces Table 6.
name: PUMA 560, Tables 4 and 5
units: deg                      # deg or rad; times in seconds
joints: [q1, q2, q3, q4, q5, q6]
limits:                         # Table 5: deg/s, deg/s^2, deg/s^3
  velocity:     [100, 95, 100, 150, 130, 110]
  acceleration: [60, 60, 75, 70, 90, 80]
  jerk:         [60, 66, 85, 70, 75, 70]
waypoints:                      # Table 4: one row per knot, one column per joint
  - [-10, 20, 15, 150, 30, 120]
  - [ 60, 50, 100, 100, 110, 60]
  - [ 20, 120, -10, 40, 90, 100]
  - [ 55, 35, 30, 10, 70, 25]
intervals: [3.4197, 2.3798, 3.2976]            # Section 6.1: h_1 … h_{m-1}
sigma: [1.5312, 1.6210, 1.5216, 1.8624, 1.6740, 1.5347]  # Section 6.1: one per joint
boundary:                       # Section 6: null velocity, acceleration and jerk at both ends
  start: {velocity: 0, acceleration: 0, jerk: 0}
  end:   {velocity: 0, acceleration: 0, jerk: 0}
interpolation: {kernel: mq, form: hermite, delta: 0.02}   # --form paper reproduces Table 6
objective: {total_time: 9.0971}    # Section 6.1: the paper compares methods at T = 9.0971 s
