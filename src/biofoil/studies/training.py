"""Training tables from sweep directories: the rows of the MPC's forward model
(:mod:`biofoil.control.forward`, whose module docstring defines them) from the simulated case
files of ``biofoil sweep`` directories.

Studies layer: it reads sweep directories (:mod:`biofoil.studies.sweep`) and writes the table
the control layer trains on (:func:`biofoil.control.forward.read_table`,
:func:`biofoil.control.forward.train`); the control layer does not import it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..control.forward import FEATURES, TABLE_COLUMNS, TARGETS
from ..control.mlp import ModelError
from ..io import write_csv_atomic
from .sweep import CaseSpec, plan, read_case_file


def _body(theta: float, d: np.ndarray) -> tuple[float, float]:
    c, s = np.cos(theta), np.sin(theta)
    return float(c * d[0] + s * d[1]), float(-s * d[0] + c * d[1])


def _state_features(st: dict) -> tuple[float, float, float]:
    V = float(np.hypot(st["u"], st["v"]))
    _, vb = _body(st["theta"], np.array([st["u"], st["v"]]))
    return V, vb / V, st["omega"]


def _step_row(a: dict, b: dict, te: tuple[float, float, float], dt2: float,
              chord: float) -> dict:
    V, vb_bar, omega = _state_features(a)
    Vb, vb_bar_b, omega_b = _state_features(b)
    dxb, dyb = _body(a["theta"], np.array([b["x"] - a["x"], b["y"] - a["y"]]))
    scale = V * dt2
    return {"q": V * dt2 / chord, "vb_bar": vb_bar, "omega_bar": omega * chord / V,
            "te_prev": te[0], "te_cur": te[1], "te_next": te[2],
            "dx_bar": dxb / scale, "dy_bar": dyb / scale, "dtheta": b["theta"] - a["theta"],
            "speed_ratio": Vb / V, "vb_bar_next": vb_bar_b, "omega_bar_next": omega_b * chord / Vb}


def sweep_rows(sweep_dir: str | Path) -> list[dict]:
    """Forward-model rows of one sweep directory (its simulated case files; mirrored cases
    are not read, the mirror is added at training time). Two steps per case (see the module
    docstring), plus, on the t_i step, the displacement to t_i + Delta_T1 with the command
    held (``chain_*``, for checking chained predictions)."""
    d = Path(sweep_dir)
    meta_path = d / "sweep.json"
    if not meta_path.is_file():
        raise ModelError(f"{d}: not a sweep directory (no sweep.json)")
    meta = json.loads(meta_path.read_text())
    spec = meta["spec"]
    dt2, dt1, chord = float(spec["dt2"]), float(spec["dt1"]), float(spec["chord"])
    p = plan([CaseSpec(**c) for c in meta["cases"]])
    rows = []
    for cid, case in sorted(p.canonical.items()):
        rec = read_case_file(d / "cases" / f"{cid}.json")
        if rec is None or rec.get("status") != "ok":
            continue
        st = rec["states"]
        pr, cu, nx = (np.radians(case.prev_deg), np.radians(case.cur_deg),
                      np.radians(case.next_deg))
        r1 = _step_row(st["cur"], st["next"], (pr, cu, nx), dt2, chord)
        V = float(np.hypot(st["cur"]["u"], st["cur"]["v"]))
        ex, ey = _body(st["cur"]["theta"], np.array([st["end"]["x"] - st["cur"]["x"],
                                                     st["end"]["y"] - st["cur"]["y"]]))
        r1.update({"chain_dx_bar": ex / (V * dt2), "chain_dy_bar": ey / (V * dt2),
                   "chain_dtheta": st["end"]["theta"] - st["cur"]["theta"],
                   "n_chain": int(round(dt1 / dt2))})
        r0 = _step_row(st["prev"], st["cur"], (0.0, pr, cu), dt2, chord)
        r0.update({"chain_dx_bar": np.nan, "chain_dy_bar": np.nan, "chain_dtheta": np.nan,
                   "n_chain": 0})
        for step, r in (("i", r1), ("i-1", r0)):
            rows.append({"source": meta.get("provenance", {}).get("command", str(d)),
                         "case_id": cid, "step": step, **r})
    return rows


def build_table(sweep_dirs: list[str | Path], out_csv: str | Path) -> int:
    """Write the forward-model training table (CSV, one row per step) from sweep
    directories; duplicate steps (the same state and angles) are kept once. Returns the number
    of rows."""
    rows, seen = [], set()
    for d in sweep_dirs:
        for r in sweep_rows(d):
            key = tuple(np.round([r[k] for k in FEATURES + TARGETS], 10))
            if key in seen:
                continue
            seen.add(key)
            rows.append(r)
    out = Path(out_csv)
    write_csv_atomic(out, TABLE_COLUMNS,
                     ({k: (repr(float(v)) if isinstance(v, float | np.floating) else v)
                       for k, v in r.items()} for r in rows))
    return len(rows)
