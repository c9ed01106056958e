"""Applications at the edge: the command line, the demo, plotting, the Gym environment."""
