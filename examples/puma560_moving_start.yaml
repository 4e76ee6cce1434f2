# The PUMA 560 task of examples/puma560.yaml started from the state the robot is in:
# each joint moving with its own velocity and acceleration at t = 0 (as a robot
# replanned mid-motion is), at rest on the last waypoint. The first waypoint is where
# the robot is now.
name: PUMA 560 from a moving start
units: deg                      # end values are in these units, like the limits
joints: [q1, q2, q3, q4, q5, q6]
limits:                         # Table 5: deg/s, deg/s^2, deg/s^3
  velocity:     [100, 95, 100, 150, 130, 110]
  acceleration: [60, 60, 75, 70, 90, 80]
  jerk:         [60, 66, 85, 70, 75, 70]
waypoints:                      # Table 4
  - [-10, 20, 15, 150, 30, 120]
  - [ 60, 50, 100, 100, 110, 60]
  - [ 20, 120, -10, 40, 90, 100]
  - [ 55, 35, 30, 10, 70, 25]
boundary:                       # one value per joint, or one number for every joint
  start: {velocity: [20, -15, 10, 0, -25, 5], acceleration: [10, -8, 0, 15, -5, 3], jerk: 0}
  end:   {velocity: 0, acceleration: 0, jerk: 0}
objective: {min_time: true}
