"""A learned forward model of the vehicle for model-predictive control.

One step of the model is one Delta_T2 = 0.25 s interval of the training sweeps: from the state
at a command instant t_i and three trailing-edge angles (theta_TE one step earlier, now, and
the candidate command reached by a linear ramp at t_i + Delta_T2) it predicts the motion over
the step and the state at its end, so that steps can be chained over a horizon:

    inputs  (FEATURES)  q = V Delta_T2 / c, v_b / V, omega c / V,
                        theta_TE,i-1, theta_TE,i, theta_TE,i+1 [rad]
    outputs (TARGETS)   dx_bar, dy_bar = displacement over the step in body axes at t_i
                                         / (V Delta_T2)   (Eq. 10 with Delta_T2 for Delta_T1)
                        dtheta = theta_{i+1} - theta_i [rad]
                        V_{i+1} / V_i, v_b / V and omega c / V at t_{i+1}

V is the speed of the centre of mass, v_b its lateral velocity in body axes (y_b 90 deg
counter-clockwise from x_b, which runs from the nose to the tail, so forward motion gives
dx_bar near -1) and omega the yaw rate (counter-clockwise positive).

Training rows come from sweep directories (``biofoil sweep``,
:func:`biofoil.studies.training.build_table`): each case file holds the states
at t_{i-1}, t_i, t_{i+1}, so a case gives two steps: t_i -> t_{i+1} with angles (prev, cur,
next) and t_{i-1} -> t_i with (0, prev, cur) (the schedules start from 0 one Delta_T2 before
t_{i-1}). The state at t_i + Delta_T1 (the command held for Delta_T1 - Delta_T2) is kept to
check chained predictions. Rows are mirror-augmented (negating every lateral quantity), as
the paper's network is. The network is the same small tanh MLP as :mod:`biofoil.control.network`
(scikit-learn, L-BFGS, fixed seed), with several outputs, saved as portable JSON.
"""

from __future__ import annotations

import csv
import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import __version__
from ..defaults import DATA_DIR, PAPER
from .mlp import MLP, MODEL_FORMAT, ModelError

FEATURES = ["q", "vb_bar", "omega_bar", "te_prev", "te_cur", "te_next"]
TARGETS = ["dx_bar", "dy_bar", "dtheta", "speed_ratio", "vb_bar_next", "omega_bar_next"]
DEFINITIONS = {
    "q": "V Delta_T2 / c at t_i (V the speed of the centre of mass)",
    "vb_bar": "v_b / V at t_i, v_b the lateral velocity in body axes",
    "omega_bar": "omega c / V at t_i, omega the yaw rate (counter-clockwise) [rad/s]",
    "te_prev": "theta_TE at t_i - Delta_T2 [rad]",
    "te_cur": "theta_TE at t_i [rad]",
    "te_next": "theta_TE at t_i + Delta_T2, reached by a linear ramp from t_i [rad]",
    "dx_bar": "displacement t_i -> t_i + Delta_T2 along x_b at t_i / (V Delta_T2)",
    "dy_bar": "displacement t_i -> t_i + Delta_T2 along y_b at t_i / (V Delta_T2)",
    "dtheta": "theta(t_i + Delta_T2) - theta(t_i) [rad]",
    "speed_ratio": "V(t_i + Delta_T2) / V(t_i)",
    "vb_bar_next": "v_b / V at t_i + Delta_T2",
    "omega_bar_next": "omega c / V at t_i + Delta_T2",
}
LATERAL_IN = [False, True, True, True, True, True]     # sign flips under the mirror
LATERAL_OUT = [False, True, True, False, True, True]
KIND = "biofoil-forward-model"


@dataclass
class ForwardModel(MLP):
    """An :class:`~biofoil.control.mlp.MLP` with the inputs FEATURES and the outputs TARGETS,
    and the step and chord of its training data."""

    dt2: float = PAPER.dt2          # Delta_T2 of one step [s]
    chord: float = PAPER.chord      # chord of the training vehicle [m]

    what = "forward-model"
    n_outputs = len(TARGETS)

    def predict(self, x: np.ndarray) -> np.ndarray:
        """Outputs (n, 6) in the order of TARGETS for inputs (n, 6) in the order of FEATURES."""
        return super().predict(x)

    def header(self) -> dict:
        return {"format": MODEL_FORMAT, "kind": KIND, "features": FEATURES, "targets": TARGETS,
                "definitions": DEFINITIONS, "dt2": self.dt2, "chord": self.chord}

    @classmethod
    def check_header(cls, d: dict, source) -> None:
        if d.get("kind") != KIND:
            raise ModelError(f"{source}: not a biofoil forward-model file (kind "
                             f"{d.get('kind')!r})")
        if d.get("format") != MODEL_FORMAT:
            raise ModelError(f"{source}: forward-model format {d.get('format')!r}, this "
                             f"biofoil reads {MODEL_FORMAT}")
        if d["features"] != FEATURES or d["targets"] != TARGETS:
            raise ModelError(f"{source}: model features/targets do not match {FEATURES} -> "
                             f"{TARGETS}")

    @classmethod
    def extra_fields(cls, d: dict) -> dict:
        return {"dt2": float(d["dt2"]), "chord": float(d["chord"])}


def load(path: str | Path) -> ForwardModel:
    """Load a forward-model file, raising :class:`~biofoil.control.mlp.ModelError`
    (one line)."""
    return ForwardModel.load(path)


def shipped_model_path() -> Path:
    """biofoil/data/forward_model.json."""
    return DATA_DIR / "forward_model.json"


def shipped_table_path() -> Path:
    """biofoil/data/forward_cases.csv, the table the shipped model was trained on."""
    return DATA_DIR / "forward_cases.csv"


def load_shipped() -> ForwardModel:
    """The shipped forward model (trained on the shipped forward_cases.csv)."""
    return load(shipped_model_path())


# --------------------------------------------------------------------------------------------
# Training data (the table is built from sweep directories by
# :func:`biofoil.studies.training.build_table`)
# --------------------------------------------------------------------------------------------
TABLE_COLUMNS = ["source", "case_id", "step", *FEATURES, *TARGETS,
                 "chain_dx_bar", "chain_dy_bar", "chain_dtheta", "n_chain"]


def read_table(path: str | Path) -> tuple[np.ndarray, np.ndarray, list[dict], str]:
    """(X, Y, rows, sha256) from a forward-model table, mirror-augmented (every row's mirror,
    lateral quantities negated, is added unless already present), in a sorted order."""
    p = Path(path)
    if not p.is_file():
        raise ModelError(f"{p}: no forward-model table")
    rows = []
    with p.open() as fh:
        reader = csv.DictReader(fh)
        missing = [k for k in FEATURES + TARGETS if k not in (reader.fieldnames or [])]
        if missing:
            raise ModelError(f"{p}: not a forward-model table (no column {missing[0]!r})")
        for r in reader:
            try:
                rows.append({k: (float(v) if k not in ("source", "case_id", "step") else v)
                             for k, v in r.items()})
            except (TypeError, ValueError) as exc:
                raise ModelError(f"{p}: bad row {r.get('case_id')!r}: {exc}") from None
    if len(rows) < 10:
        raise ModelError(f"{p}: only {len(rows)} rows, need at least 10")
    a = np.array([[r[k] for k in FEATURES + TARGETS] for r in rows])
    sign = np.array([-1.0 if f else 1.0 for f in LATERAL_IN + LATERAL_OUT])
    key = {tuple(np.round(r, 9)) for r in a}
    mir = np.array([r * sign for r in a if tuple(np.round(r * sign, 9) + 0.0) not in key])
    if len(mir):
        a = np.vstack([a, mir])
    a = a[np.lexsort(a.T[::-1])]
    h = hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()
    n = len(FEATURES)
    return a[:, :n], a[:, n:], rows, h


# --------------------------------------------------------------------------------------------
# Training
# --------------------------------------------------------------------------------------------
def fit(X: np.ndarray, Y: np.ndarray, hidden=(20, 20), seed: int = 0, max_iter: int = 4000,
        dt2: float = PAPER.dt2, chord: float = PAPER.chord) -> ForwardModel:
    """Train one network (scikit-learn MLPRegressor, tanh, L-BFGS, standardised inputs and
    outputs; :meth:`MLP.fit`)."""
    return ForwardModel.fit(X, Y, hidden, seed, max_iter=max_iter, alpha=1e-5, dt2=dt2,
                            chord=chord)


def metrics(model: ForwardModel, X: np.ndarray, Y: np.ndarray) -> dict:
    """Per-target rms and max absolute error, and the unexplained variance fraction."""
    e = model.predict(X) - Y
    var = Y.var(axis=0)
    return {t: {"rms": float(np.sqrt(np.mean(e[:, j] ** 2))),
                "max_abs": float(np.abs(e[:, j]).max()),
                "unexplained": float(np.mean(e[:, j] ** 2) / var[j]) if var[j] > 0 else 0.0}
            for j, t in enumerate(TARGETS)} | {"n": int(len(Y))}


def chain(model: ForwardModel, x0: np.ndarray, commands: np.ndarray,
          bias: np.ndarray | float = 0.0) -> np.ndarray:
    """Chain the model over commands (n, H) from initial inputs x0 (n, 6): returns (n, H, 3)
    of (x_b, y_b, theta change) [in units of V0 Delta_T2; rad] accumulated in body axes at the
    start. Step k ramps from the previous command to commands[:, k]. ``bias`` (per target) is
    added to every predicted step (the MPC's disturbance estimate)."""
    x = np.array(x0, dtype=float)
    n, H = commands.shape
    pos = np.zeros((n, 2))
    th = np.zeros(n)
    scale = np.ones(n)          # V_k / V_0
    out = np.zeros((n, H, 3))
    for k in range(H):
        x[:, 5] = commands[:, k]
        y = model.predict(x) + bias
        c, s = np.cos(th), np.sin(th)
        d = scale[:, None] * y[:, :2]
        pos += np.column_stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1]])
        th = th + y[:, 2]
        out[:, k, :2], out[:, k, 2] = pos, th
        scale = scale * y[:, 3]
        x = np.column_stack([x[:, 0] * y[:, 3], y[:, 4], y[:, 5], x[:, 4], x[:, 5], x[:, 5]])
    return out


def train(table: str | Path, sizes=((10, 10), (20, 20), (30, 30)), seed: int = 0,
          holdout: float = 0.2) -> tuple[ForwardModel, dict]:
    """Try the hidden sizes on a random 80/20 split (by case, so a case's two steps and its
    mirror stay on one side), keep the smallest whose held-out error (mean unexplained
    variance over the targets) is within 10 % of the best, refit it on all the data. The
    report also holds the error of chained four-step predictions against the simulated
    state at t_i + Delta_T1 (on the held-out cases, with the held-out fit)."""
    X, Y, rows, digest = read_table(table)
    rng = np.random.default_rng(seed)
    ids = sorted({r["case_id"] for r in rows})
    test_ids = set(rng.permutation(ids)[: max(1, int(round(holdout * len(ids))))].tolist())
    # a row is held out if its (unmirrored or mirrored) source case is
    feats = np.array([[r[k] for k in FEATURES] for r in rows])
    test_keys = set()
    sign_in = np.array([-1.0 if f else 1.0 for f in LATERAL_IN])
    for r, f in zip(rows, feats, strict=True):
        if r["case_id"] in test_ids:
            test_keys.add(tuple(np.round(f, 9)))
            test_keys.add(tuple(np.round(f * sign_in, 9) + 0.0))
    te = np.array([tuple(np.round(x, 9) + 0.0) in test_keys for x in X])
    trials = []
    for h in sizes:
        m = fit(X[~te], Y[~te], h, seed)
        held = metrics(m, X[te], Y[te])
        score = float(np.mean([held[t]["unexplained"] for t in TARGETS]))
        trials.append({"hidden": list(h), "train": metrics(m, X[~te], Y[~te]),
                       "held_out": held, "score": score, "_model": m})
    best = min(t["score"] for t in trials)
    chosen = next(t for t in trials if t["score"] <= 1.1 * best)
    chained = _chain_check(chosen["_model"], [r for r in rows if r["case_id"] in test_ids])
    model = fit(X, Y, tuple(chosen["hidden"]), seed)
    for t in trials:
        t.pop("_model")
    report = {"trials": trials, "chosen_hidden": chosen["hidden"],
              "chosen_held_out": chosen["held_out"], "chained_held_out": chained,
              "all_data": metrics(model, X, Y), "training_rows": int(len(Y)),
              "training_data_sha256": digest}
    model.meta.update({"biofoil_version": __version__, "training_data_sha256": digest,
                       "report": report})
    return model, report


def _chain_check(model: ForwardModel, rows: list[dict]) -> dict:
    rr = [r for r in rows if r["n_chain"] > 0 and np.isfinite(r["chain_dx_bar"])]
    if not rr:
        return {"n": 0}
    x0 = np.array([[r[k] for k in FEATURES] for r in rr])
    H = int(rr[0]["n_chain"])
    cmd = np.repeat(x0[:, 5:6], H, axis=1)
    p = chain(model, x0, cmd)[:, -1]
    ex = p[:, 0] - np.array([r["chain_dx_bar"] for r in rr])
    ey = p[:, 1] - np.array([r["chain_dy_bar"] for r in rr])
    eth = p[:, 2] - np.array([r["chain_dtheta"] for r in rr])
    q = x0[:, 0]           # V Delta_T2 / c: chain units -> chords
    return {"n": len(rr), "horizon_steps": H,
            "position_rms_c": float(np.sqrt(np.mean((ex * q) ** 2 + (ey * q) ** 2))),
            "position_max_c": float(np.max(np.hypot(ex * q, ey * q))),
            "theta_rms_deg": float(np.degrees(np.sqrt(np.mean(eth**2)))),
            "theta_max_deg": float(np.degrees(np.abs(eth).max()))}
