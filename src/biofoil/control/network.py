"""The controller network of the paper (Fig. 10, Eq. 13):

    theta_TE,i+1 = f(theta_TE,i, K, dy_bar, dtheta)

four inputs, two hidden layers with tanh, a linear output; inputs and output standardised.
Trained with scikit-learn's MLPRegressor (L-BFGS, fixed seed, so training is reproducible),
saved as portable JSON (weights, scaling, feature definitions, hash of the training data,
package version). Loading and prediction need only numpy.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import __version__
from ..defaults import DATA_DIR

FEATURES = ["theta_te_deg", "k", "dy_bar", "dtheta_deg"]
TARGET = "theta_te_next_deg"
DEFINITIONS = {
    "theta_te_deg": "theta_TE,i [deg]: trailing-edge angle now",
    "k": "Eq. 12: (theta_TE,i - theta_TE,i-1) c / (V Delta_T2), Delta_T2 = 0.25 s, rad",
    "dy_bar": "Eq. 10b: lateral offset of the target point in body axes / (V Delta_T1)",
    "dtheta_deg": "Eq. 11: theta_i - theta_i-1 [deg], pitch change over Delta_T2",
    "theta_te_next_deg": "theta_TE,i+1 [deg]: the command to reach one Delta_T2 later",
}
MODEL_FORMAT = 1


class ModelError(ValueError):
    """A model file that is missing, corrupt or incompatible."""


@dataclass
class Network:
    """A small tanh MLP evaluated with numpy."""

    weights: list[np.ndarray]
    biases: list[np.ndarray]
    x_mean: np.ndarray
    x_std: np.ndarray
    y_mean: float
    y_std: float
    meta: dict

    def predict(self, x: np.ndarray) -> np.ndarray:
        """theta_TE,i+1 [deg] for inputs (n, 4) in the order of FEATURES."""
        h = (np.atleast_2d(np.asarray(x, dtype=float)) - self.x_mean) / self.x_std
        for w, b in zip(self.weights[:-1], self.biases[:-1], strict=True):
            h = np.tanh(h @ w + b)
        y = h @ self.weights[-1] + self.biases[-1]
        return y[:, 0] * self.y_std + self.y_mean

    def to_dict(self) -> dict:
        return {"format": MODEL_FORMAT, "features": FEATURES, "target": TARGET,
                "definitions": DEFINITIONS,
                "weights": [w.tolist() for w in self.weights],
                "biases": [b.tolist() for b in self.biases],
                "x_mean": self.x_mean.tolist(), "x_std": self.x_std.tolist(),
                "y_mean": self.y_mean, "y_std": self.y_std, "meta": self.meta}

    def save(self, path: str | Path) -> Path:
        from ..io import write_text_atomic

        return write_text_atomic(path, json.dumps(self.to_dict(), indent=1), suffix=".json")


def read_json_object(path: Path, what: str) -> dict:
    """The JSON object in ``path``, or ModelError (one line) naming the file and ``what`` it
    should have been (missing, unreadable, not JSON, not an object)."""
    try:
        d = json.loads(path.read_text())
    except FileNotFoundError:
        raise ModelError(f"{path}: {what} file not found") from None
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise ModelError(f"{path}: not a biofoil {what} file ({exc.__class__.__name__})") from None
    if not isinstance(d, dict):
        raise ModelError(f"{path}: not a biofoil {what} file (a JSON {type(d).__name__}, "
                         "expected an object)")
    return d


def load(path: str | Path) -> Network:
    """Load a model file, raising ModelError (one line) if it is unusable."""
    path = Path(path)
    d = read_json_object(path, "model")
    try:
        if d.get("format") != MODEL_FORMAT:
            raise ModelError(f"{path}: model format {d.get('format')!r}, this biofoil reads "
                             f"{MODEL_FORMAT}")
        if d["features"] != FEATURES or d["target"] != TARGET:
            raise ModelError(f"{path}: model features {d['features']} do not match {FEATURES}")
        net = Network([np.asarray(w, float) for w in d["weights"]],
                      [np.asarray(b, float) for b in d["biases"]],
                      np.asarray(d["x_mean"], float), np.asarray(d["x_std"], float),
                      float(d["y_mean"]), float(d["y_std"]), d.get("meta", {}))
        if not np.all(np.isfinite(net.predict(np.zeros((1, len(FEATURES)))))) or not all(
                np.all(np.isfinite(a)) for a in [*net.weights, *net.biases, net.x_std]):
            raise ModelError(f"{path}: corrupt model file (non-finite weights or scaling)")
    except ModelError:
        raise
    except (KeyError, TypeError, ValueError) as exc:
        raise ModelError(f"{path}: corrupt model file ({exc.__class__.__name__}: {exc})") from None
    return net


def shipped_model_path() -> Path:
    return DATA_DIR / "paper_nn.json"


def load_shipped() -> Network:
    return load(shipped_model_path())


# --------------------------------------------------------------------------------------------
def training_table(path: str | Path) -> tuple[np.ndarray, np.ndarray, str]:
    """(X, y, sha256) from a sweep directory's cases.csv (or the csv itself); mirror-augmented:
    every row's mirror (all four inputs and the target negated) is added unless already
    present. Only status 'ok' rows."""
    import csv

    p = Path(path)
    if not p.exists():
        raise ModelError(f"{p}: sweep table not found (a sweep directory or its cases.csv)")
    f = p / "cases.csv" if p.is_dir() else p
    if not f.is_file():
        raise ModelError(f"{p}: no cases.csv (run `biofoil sweep` first)")
    rows = []
    need = ["status", *FEATURES, TARGET]
    try:
        with f.open(newline="") as fh:
            reader = csv.DictReader(fh)
            missing = [k for k in need if k not in (reader.fieldnames or [])]
            if missing:
                raise ModelError(f"{f}: not a sweep table: no column {missing[0]!r}")
            for r in reader:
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
    except (UnicodeDecodeError, csv.Error) as exc:
        raise ModelError(f"{f}: not a CSV sweep table ({exc.__class__.__name__})") from None
    if len(rows) < 10:
        raise ModelError(f"{f}: only {len(rows)} usable rows, need at least 10")
    a = np.asarray(rows)
    key = {tuple(np.round(r, 9)) for r in a}
    mir = np.array([-r for r in a if tuple(np.round(-r, 9) + 0.0) not in key])
    if len(mir):
        a = np.vstack([a, mir])
    a = a[np.lexsort(a.T[::-1])]  # order-independent
    h = hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()
    return a[:, :4], a[:, 4], h


def fit(X: np.ndarray, y: np.ndarray, hidden: tuple[int, int] = (10, 10), seed: int = 0,
        max_iter: int = 5000) -> Network:
    """Train one network (scikit-learn MLPRegressor, tanh, L-BFGS)."""
    from sklearn.neural_network import MLPRegressor

    xm, xs = X.mean(axis=0), X.std(axis=0)
    xs[xs == 0] = 1.0
    ym, ys = float(y.mean()), float(y.std() or 1.0)
    m = MLPRegressor(hidden_layer_sizes=hidden, activation="tanh", solver="lbfgs",
                     max_iter=max_iter, random_state=seed, tol=1e-10, alpha=1e-6)
    m.fit((X - xm) / xs, (y - ym) / ys)
    return Network([w.copy() for w in m.coefs_], [b.copy() for b in m.intercepts_], xm, xs,
                   ym, ys, {"hidden": list(hidden), "seed": seed, "n_iter": int(m.n_iter_)})


def metrics(net: Network, X: np.ndarray, y: np.ndarray) -> dict:
    e = net.predict(X) - y
    return {"rms_deg": float(np.sqrt(np.mean(e**2))), "max_abs_deg": float(np.abs(e).max()),
            "sse_fraction": float(np.sum(e**2) / np.sum((y - y.mean()) ** 2)),
            "n": int(len(y))}


def train(table: str | Path, sizes=((5, 5), (10, 10), (20, 20)), seed: int = 0,
          holdout: float = 0.2) -> tuple[Network, dict]:
    """Try the hidden sizes on a random 80/20 split, choose the smallest whose held-out RMS is
    within 10 % of the best, refit it on all the data. Returns (network, report)."""
    X, y, digest = training_table(table)
    rng = np.random.default_rng(seed)
    idx = rng.permutation(len(y))
    n_test = max(1, int(round(holdout * len(y))))
    te, tr = idx[:n_test], idx[n_test:]
    trials = []
    for h in sizes:
        net = fit(X[tr], y[tr], tuple(h), seed)
        trials.append({"hidden": list(h), "train": metrics(net, X[tr], y[tr]),
                       "held_out": metrics(net, X[te], y[te])})
    best = min(t["held_out"]["rms_deg"] for t in trials)
    chosen = next(t for t in trials if t["held_out"]["rms_deg"] <= 1.1 * best)
    net = fit(X, y, tuple(chosen["hidden"]), seed)
    report = {"trials": trials, "chosen_hidden": chosen["hidden"],
              "chosen_held_out": chosen["held_out"], "all_data": metrics(net, X, y),
              "training_rows": int(len(y)), "training_data_sha256": digest}
    net.meta.update({"biofoil_version": __version__, "training_data_sha256": digest,
                     "report": report})
    return net, report
