"""The small multilayer perceptron behind the paper's network (:mod:`biofoil.control.network`)
and the MPC's forward model (:mod:`biofoil.control.forward`):

    y = (tanh(... tanh(((x - x_mean) / x_std) W_1 + b_1) ...) W_n + b_n) y_std + y_mean

inputs and outputs standardised, tanh hidden layers, a linear output layer. Fitted with
scikit-learn's MLPRegressor (L-BFGS, a fixed seed, so fitting is reproducible; scikit-learn is
imported only by :meth:`MLP.fit`), saved as portable JSON; loading and prediction need only
numpy. A subclass names its file kind (``what``), writes its own header keys (``header``) and
checks them on loading (``check_header``, ``extra_fields``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np

MODEL_FORMAT = 1


class ModelError(ValueError):
    """A model file that is missing, corrupt or incompatible."""


def json_object(text: str, source, what: str) -> dict:
    """The JSON object in ``text``, or ModelError (one line) naming ``source`` and ``what`` it
    should have been (not JSON, not an object)."""
    try:
        d = json.loads(text)
    except ValueError as exc:
        raise ModelError(f"{source}: not a biofoil {what} file ({exc.__class__.__name__})") \
            from None
    if not isinstance(d, dict):
        raise ModelError(f"{source}: not a biofoil {what} file (a JSON {type(d).__name__}, "
                         "expected an object)")
    return d


def read_json_object(path: Path, what: str) -> dict:
    """The JSON object in ``path``, or ModelError (one line) naming the file and ``what`` it
    should have been (missing, unreadable, not JSON, not an object)."""
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ModelError(f"{path}: {what} file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelError(f"{path}: not a biofoil {what} file ({exc.__class__.__name__})") from None
    return json_object(text, path, what)


@dataclass
class MLP:
    """A tanh MLP evaluated with numpy. ``y_mean``, ``y_std`` are floats for a model fitted to
    a 1-D target, arrays (n_out,) otherwise."""

    weights: list[np.ndarray]
    biases: list[np.ndarray]
    x_mean: np.ndarray
    x_std: np.ndarray
    y_mean: np.ndarray | float
    y_std: np.ndarray | float
    meta: dict = field(default_factory=dict)

    what: ClassVar[str] = "model"       # the file kind, in error messages
    n_outputs: ClassVar[int | None] = None  # checked on loading if set

    # ---------------------------------------------------------------------------------------
    def predict(self, x: np.ndarray) -> np.ndarray:
        """Outputs (n, n_out) for inputs (n, n_in)."""
        h = (np.atleast_2d(np.asarray(x, dtype=float)) - self.x_mean) / self.x_std
        for w, b in zip(self.weights[:-1], self.biases[:-1], strict=True):
            h = np.tanh(h @ w + b)
        return (h @ self.weights[-1] + self.biases[-1]) * self.y_std + self.y_mean

    @classmethod
    def fit(cls, X: np.ndarray, y: np.ndarray, hidden=(10, 10), seed: int = 0,
            max_iter: int = 5000, alpha: float = 1e-6, **fields) -> MLP:
        """Fit to inputs (n, n_in) and targets (n,) or (n, n_out) (scikit-learn
        MLPRegressor: tanh, L-BFGS, tol 1e-10, L2 penalty ``alpha``, seed ``seed``; stopping at
        ``max_iter`` is by design, so its ConvergenceWarning is silenced). ``fields`` go to
        the constructor; ``meta`` records hidden, seed and n_iter."""
        import warnings

        from sklearn.exceptions import ConvergenceWarning
        from sklearn.neural_network import MLPRegressor

        xm, xs = X.mean(axis=0), X.std(axis=0)
        xs[xs == 0] = 1.0
        if y.ndim == 1:
            ym, ys = float(y.mean()), float(y.std() or 1.0)
        else:
            ym, ys = y.mean(axis=0), y.std(axis=0)
            ys[ys == 0] = 1.0
        m = MLPRegressor(hidden_layer_sizes=tuple(hidden), activation="tanh", solver="lbfgs",
                         max_iter=max_iter, random_state=seed, tol=1e-10, alpha=alpha)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            m.fit((X - xm) / xs, (y - ym) / ys)
        return cls([w.copy() for w in m.coefs_], [b.copy() for b in m.intercepts_], xm, xs,
                   ym, ys, {"hidden": list(hidden), "seed": seed, "n_iter": int(m.n_iter_)},
                   **fields)

    # ---------------------------------------------------------------------------------------
    def header(self) -> dict:
        """The keys written before the weights (a subclass's format, features, ...)."""
        return {}

    @classmethod
    def check_header(cls, d: dict, source) -> None:
        """Raise ModelError (one line) if ``d`` is not a file of this kind."""

    @classmethod
    def extra_fields(cls, d: dict) -> dict:
        """Constructor arguments of a subclass read from ``d``."""
        return {}

    def to_dict(self) -> dict:
        def out(a):
            return float(a) if np.ndim(a) == 0 else np.asarray(a).tolist()

        return {**self.header(), "weights": [w.tolist() for w in self.weights],
                "biases": [b.tolist() for b in self.biases],
                "x_mean": self.x_mean.tolist(), "x_std": self.x_std.tolist(),
                "y_mean": out(self.y_mean), "y_std": out(self.y_std), "meta": self.meta}

    @classmethod
    def from_dict(cls, d: dict, source="<dict>") -> MLP:
        """The model in ``d`` (as :meth:`to_dict` writes it); ModelError (one line naming
        ``source``) if it is not of this kind, corrupt or incompatible."""
        try:
            cls.check_header(d, source)

            def inp(a):
                a = np.asarray(a, float)
                return float(a) if a.ndim == 0 else a

            m = cls([np.asarray(w, float) for w in d["weights"]],
                    [np.asarray(b, float) for b in d["biases"]],
                    np.asarray(d["x_mean"], float), np.asarray(d["x_std"], float),
                    inp(d["y_mean"]), inp(d["y_std"]), d.get("meta", {}),
                    **cls.extra_fields(d))
            y0 = MLP.predict(m, np.zeros((1, len(m.x_mean))))
            if cls.n_outputs is not None and y0.shape != (1, cls.n_outputs):
                raise ValueError("output size")
            if not np.all(np.isfinite(y0)) or not all(
                    np.all(np.isfinite(a)) for a in [*m.weights, *m.biases, m.x_std]):
                raise ModelError(f"{source}: corrupt {cls.what} file (non-finite weights or "
                                 "scaling)")
        except ModelError:
            raise
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelError(f"{source}: corrupt {cls.what} file ({exc.__class__.__name__}: "
                             f"{exc})") from None
        return m

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=1)

    @classmethod
    def from_json(cls, text: str, source="<string>") -> MLP:
        return cls.from_dict(json_object(text, source, cls.what), source)

    def save(self, path: str | Path) -> Path:
        """Write the model as JSON (atomically) and return the path."""
        from ..io import write_text_atomic

        return write_text_atomic(path, self.to_json(), suffix=".json")

    @classmethod
    def load(cls, path: str | Path) -> MLP:
        """Load a model file, raising ModelError (one line) if it is unusable."""
        path = Path(path)
        return cls.from_dict(read_json_object(path, cls.what), path)

