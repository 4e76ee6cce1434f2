# Single-link task of the paper, Section 5 (after its ref. [20]): five knots 2 s
# apart, sigma = 1, null velocity, acceleration and jerk at both ends; no limits.
# As written this is the MQ-RBF row of Table 3; --kernel ga|imq|iq gives the other rows.
name: Single link, Section 5 and Table 3
units: deg
joints: [q]
waypoints:
  - [120]
  - [60]
  - [80]
  - [120]
  - [0]
intervals: [2, 2, 2, 2]
sigma: 1
boundary:
  start: {velocity: 0, acceleration: 0, jerk: 0}
  end:   {velocity: 0, acceleration: 0, jerk: 0}
interpolation: {kernel: mq, form: paper, delta: 0.02}   # the paper's six virtual centres (Eq. 21)
