"""biofoil: 2-D unsteady panel method for a biomimetic underwater vehicle (Galls & Rediniotis).

The notebook API (SI units; inertial frame x right, y up, angles counter-clockwise; see
docs/conventions.md):

    load_case(path)            -> a validated case (prescribed, free-swimming or navigation)
    parse_case(dict)           -> the same from a dictionary
    run_case(case)             -> Record of a prescribed-motion run (time histories)
    run_free(case)             -> FreeRecord of a free-swimming vehicle
    navigate(case, path, controller, sampling_s, lookahead_s, max_time_s) -> NavResult
    Path2D(points)             -> the waypoint path (cubic spline by arc length)
    PaperController(net, lookahead_s, chord), load_model(path), shipped_model()
    make_controller(name)      -> "paper-nn" | "los-pid" | "mpc" | "module:Class"
                                  (Controller protocol: reset(), act(obs) -> theta_TE [rad];
                                  observation(...) builds obs; docs/controllers.md)
    run_sweep(cases, spec, out_dir), paper_cases(), random_cases(n, seed), SweepSpec
    train(table)               -> (Network, report)
    run_validation(names)      -> validation results with measured deviations
    WaypointEnv(case, path)    -> the Gymnasium environment (biofoil/Waypoint-v0; docs/envs.md)

Everything is imported lazily, so `import biofoil` stays light.
"""

__version__ = "0.1.0"

_API = {
    "load_case": ("config", "load_case"), "parse_case": ("config", "parse_case"),
    "run_case": ("sim.simulation", "run_case"), "run_free": ("sim.freeswim", "run_free"),
    "navigate": ("control.navigation", "navigate"), "Path2D": ("control.navigation", "Path2D"),
    "PaperController": ("control.paper", "PaperController"),
    "load_model": ("control.network", "load"),
    "shipped_model": ("control.network", "load_shipped"),
    "train": ("control.network", "train"), "run_sweep": ("studies.sweep", "run_sweep"),
    "paper_cases": ("studies.sweep", "paper_cases"),
    "random_cases": ("studies.sweep", "random_cases"),
    "SweepSpec": ("studies.sweep", "SweepSpec"), "CaseSpec": ("studies.sweep", "CaseSpec"),
    "run_validation": ("studies.validation.cases", "run_validation"),
    "WaypointEnv": ("envs", "WaypointEnv"),
    "make_controller": ("control.controllers", "make_controller"),
    "Controller": ("control.controllers", "Controller"),
    "observation": ("control.navigation", "observation"),
}
__all__ = ["__version__", *_API]


def __getattr__(name):
    if name in _API:
        import importlib

        mod, attr = _API[name]
        return getattr(importlib.import_module(f".{mod}", __name__), attr)
    raise AttributeError(f"module 'biofoil' has no attribute {name!r}")
