"""The controller network of the paper (Fig. 10, Eq. 13):

    theta_TE,i+1 = f(theta_TE,i, K, dy_bar, dtheta)

four inputs, two hidden layers with tanh, a linear output; inputs and output standardised.
Trained with scikit-learn's MLPRegressor (L-BFGS, fixed seed, so training is reproducible),
saved as portable JSON (weights, scaling, feature definitions, hash of the training data,
package version). Loading and prediction need only numpy.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import __version__
from ..defaults import DATA_DIR, PAPER
from .mlp import MLP, MODEL_FORMAT, ModelError, read_json_object

__all__ = ["DEFINITIONS", "FEATURES", "MODEL_FORMAT", "TARGET", "ModelError", "Network", "fit",
           "load", "load_shipped", "metrics", "read_json_object", "shipped_model_path",
           "train", "training_cases", "training_table"]

FEATURES = ["theta_te_deg", "k", "dy_bar", "dtheta_deg"]
TARGET = "theta_te_next_deg"
DEFINITIONS = {
    "theta_te_deg": "theta_TE,i [deg]: trailing-edge angle now",
    "k": f"Eq. 12: (theta_TE,i - theta_TE,i-1) c / (V Delta_T2), Delta_T2 = {PAPER.dt2:g} s, "
         "rad",
    "dy_bar": "Eq. 10b: lateral offset of the target point in body axes / (V Delta_T1)",
    "dtheta_deg": "Eq. 11: theta_i - theta_i-1 [deg], pitch change over Delta_T2",
    "theta_te_next_deg": "theta_TE,i+1 [deg]: the command to reach one Delta_T2 later",
}


@dataclass
class Network(MLP):
    """The paper's network: an :class:`~biofoil.control.mlp.MLP` with the four inputs of
    FEATURES and one output, TARGET."""

    n_outputs = 1

    def predict(self, x: np.ndarray) -> np.ndarray:
        """theta_TE,i+1 [deg] for inputs (n, 4) in the order of FEATURES."""
        return super().predict(x)[:, 0]

    def header(self) -> dict:
        return {"format": MODEL_FORMAT, "features": FEATURES, "target": TARGET,
                "definitions": DEFINITIONS}

    @classmethod
    def check_header(cls, d: dict, source) -> None:
        if d.get("format") != MODEL_FORMAT:
            raise ModelError(f"{source}: model format {d.get('format')!r}, this biofoil reads "
                             f"{MODEL_FORMAT}")
        if d["features"] != FEATURES or d["target"] != TARGET:
            raise ModelError(f"{source}: model features {d['features']} do not match "
                             f"{FEATURES}")


def load(path: str | Path) -> Network:
    """Load a model file, raising ModelError (one line) if it is unusable."""
    return Network.load(path)


def shipped_model_path() -> Path:
    return DATA_DIR / "paper_nn.json"


def load_shipped() -> Network:
    return load(shipped_model_path())


# --------------------------------------------------------------------------------------------
def training_table(path: str | Path) -> tuple[np.ndarray, np.ndarray, str]:
    """(X, y, sha256) from a sweep directory's cases.csv (or the csv itself); mirror-augmented:
    every row's mirror (all four inputs and the target negated) is added unless already
    present. Only status 'ok' rows. (:func:`training_cases` also gives each row's case.)"""
    X, y, digest, _ = training_cases(path)
    return X, y, digest


def training_cases(path: str | Path) -> tuple[np.ndarray, np.ndarray, str, np.ndarray]:
    """:func:`training_table` and, per row, its case group: the case id of cases.csv that
    the row belongs to, a mirrored case (``mirrored_from``) and an added mirror row counting
    as their source case, so that a case and its mirror always fall on the same side of a
    split."""
    import csv

    p = Path(path)
    if not p.exists():
        raise ModelError(f"{p}: sweep table not found (a sweep directory or its cases.csv)")
    f = p / "cases.csv" if p.is_dir() else p
    if not f.is_file():
        raise ModelError(f"{p}: no cases.csv (run `biofoil sweep` first)")
    rows, groups = [], []
    need = ["status", *FEATURES, TARGET]
    try:
        with f.open(newline="") as fh:
            reader = csv.DictReader(fh)
            missing = [k for k in need if k not in (reader.fieldnames or [])]
            if missing:
                raise ModelError(f"{f}: not a sweep table: no column {missing[0]!r}")
            for i, r in enumerate(reader):
                if r.get("status") != "ok":
                    continue
                try:
                    vals = [float(r[k]) for k in FEATURES] + [float(r[TARGET])]
                except (KeyError, TypeError, ValueError) as exc:
                    raise ModelError(f"{f}: bad row {r.get('case_id')!r}: {exc}") from None
                bad = [k for k, v in zip(need[1:], vals, strict=True) if not np.isfinite(v)]
                if bad:
                    raise ModelError(f"{f}: row {r.get('case_id')!r}: {bad[0]} is not finite")
                rows.append(vals)
                groups.append(r.get("mirrored_from") or r.get("case_id") or f"row{i}")
    except (UnicodeDecodeError, csv.Error) as exc:
        raise ModelError(f"{f}: not a CSV sweep table ({exc.__class__.__name__})") from None
    if len(rows) < 10:
        raise ModelError(f"{f}: only {len(rows)} usable rows, need at least 10")
    a = np.asarray(rows)
    g = list(groups)
    key = {tuple(np.round(r, 9)) for r in a}
    add = [(i, -r) for i, r in enumerate(a) if tuple(np.round(-r, 9) + 0.0) not in key]
    if add:
        a = np.vstack([a, np.array([r for _, r in add])])
        g += [groups[i] for i, _ in add]
    order = np.lexsort(a.T[::-1])  # order-independent
    a = a[order]
    h = hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()
    return a[:, :4], a[:, 4], h, np.asarray(g, dtype=object)[order]


def fit(X: np.ndarray, y: np.ndarray, hidden: tuple[int, int] = (10, 10), seed: int = 0,
        max_iter: int = 5000) -> Network:
    """Train one network (scikit-learn MLPRegressor, tanh, L-BFGS; :meth:`MLP.fit`)."""
    return Network.fit(X, y, hidden, seed, max_iter=max_iter, alpha=1e-6)


def metrics(net: Network, X: np.ndarray, y: np.ndarray) -> dict:
    e = net.predict(X) - y
    return {"rms_deg": float(np.sqrt(np.mean(e**2))), "max_abs_deg": float(np.abs(e).max()),
            "sse_fraction": float(np.sum(e**2) / np.sum((y - y.mean()) ** 2)),
            "n": int(len(y))}


def train(table: str | Path, sizes=((5, 5), (10, 10), (20, 20)), seed: int = 0,
          holdout: float = 0.2) -> tuple[Network, dict]:
    """Try the hidden sizes on a split by case (``holdout`` of the case groups, a case and
    its mirror together, drawn with ``seed``; never by row of the mirror-augmented table),
    choose the smallest whose held-out RMS is within 10 % of the best, refit it on all the
    data. Returns (network, report): the report names the ``train_cases`` and
    ``heldout_cases`` (case ids of cases.csv) and the chosen model's ``heldout_rms_deg``."""
    X, y, digest, groups = training_cases(table)
    names = np.array(sorted(set(groups)), dtype=object)
    rng = np.random.default_rng(seed)
    n_test = min(len(names) - 1, max(1, int(round(holdout * len(names)))))
    held = set(names[rng.permutation(len(names))[:n_test]])
    is_te = np.array([gi in held for gi in groups])
    te, tr = np.flatnonzero(is_te), np.flatnonzero(~is_te)
    trials = []
    for h in sizes:
        net = fit(X[tr], y[tr], tuple(h), seed)
        trials.append({"hidden": list(h), "train": metrics(net, X[tr], y[tr]),
                       "held_out": metrics(net, X[te], y[te])})
    best = min(t["held_out"]["rms_deg"] for t in trials)
    chosen = next(t for t in trials if t["held_out"]["rms_deg"] <= 1.1 * best)
    net = fit(X, y, tuple(chosen["hidden"]), seed)
    cases = _case_ids(table)
    report = {"trials": trials, "chosen_hidden": chosen["hidden"],
              "chosen_held_out": chosen["held_out"],
              "heldout_rms_deg": chosen["held_out"]["rms_deg"],
              "split": "by case: a case and its mirror on the same side",
              "train_cases": [c for c in cases if cases[c] not in held],
              "heldout_cases": [c for c in cases if cases[c] in held],
              "all_data": metrics(net, X, y),
              "training_rows": int(len(y)), "training_data_sha256": digest}
    net.meta.update({"biofoil_version": __version__, "training_data_sha256": digest,
                     "report": report})
    return net, report


def _case_ids(table: str | Path) -> dict:
    """{case id: its group} of the 'ok' rows of a sweep table, in file order."""
    import csv

    p = Path(table)
    f = p / "cases.csv" if p.is_dir() else p
    with f.open(newline="") as fh:
        return {r["case_id"]: (r.get("mirrored_from") or r["case_id"])
                for r in csv.DictReader(fh) if r.get("status") == "ok" and r.get("case_id")}
