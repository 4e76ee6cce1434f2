# Hardware abstraction (CanBus, Clock) arrives with the control loop (issue 5).
