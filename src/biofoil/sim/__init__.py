"""The simulation: the step of named phases, body dynamics and coupling, the clock, recorders."""
