# UR5e experiment of the paper, Section 7: the PUMA 560 task of Section 6 with the knots
# of joints 2, 3 and 4 sign-inverted to keep clear of the workbench; limits from Table 5
# and the Section 6.1 optimum (T = 9.0971 s) unchanged.
name: UR5e, Section 7
units: deg
joints: [shoulder_pan, shoulder_lift, elbow, wrist_1, wrist_2, wrist_3]
limits:                         # Table 5: deg/s, deg/s^2, deg/s^3
  velocity:     [100, 95, 100, 150, 130, 110]
  acceleration: [60, 60, 75, 70, 90, 80]
  jerk:         [60, 66, 85, 70, 75, 70]
waypoints:                      # Table 4 with columns 2-4 negated, as listed in Section 7
  - [-10, -20, -15, -150, 30, 120]
  - [ 60, -50, -100, -100, 110, 60]
  - [ 20, -120, 10, -40, 90, 100]
  - [ 55, -35, -30, -10, 70, 25]
intervals: [3.4197, 2.3798, 3.2976]
sigma: [1.5312, 1.6210, 1.5216, 1.8624, 1.6740, 1.5347]
boundary:
  start: {velocity: 0, acceleration: 0, jerk: 0}
  end:   {velocity: 0, acceleration: 0, jerk: 0}
interpolation: {kernel: mq, form: hermite, delta: 0.02}
