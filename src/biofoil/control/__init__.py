"""Control: the paper's network, the forward model, controllers, waypoint navigation."""
