"""The shared MLP (biofoil.control.mlp) behind the paper network and the forward model: the
shipped files load unchanged and predict what the code before the MLP class predicted, bit for
bit; fitting is the pre-MLP fitting; JSON in and out; one-line errors for bad files."""

import json
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from biofoil.control import forward, network
from biofoil.control.mlp import MLP, ModelError


def _grid4():
    axes = [np.linspace(-40, 40, 5), np.linspace(-3, 3, 5), np.linspace(-1.5, 1.5, 5),
            np.linspace(-20, 20, 5)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 4)


def _grid6():
    axes = [np.linspace(0.2, 0.5, 3), np.linspace(-0.3, 0.3, 3), np.linspace(-1, 1, 3),
            *[np.linspace(-0.6, 0.6, 3)] * 3]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 6)


def _reference_predict(d: dict, x: np.ndarray) -> np.ndarray:
    """The predict of network.py / forward.py before the MLP class, on the raw JSON."""
    ws = [np.asarray(w, float) for w in d["weights"]]
    bs = [np.asarray(b, float) for b in d["biases"]]
    h = (np.atleast_2d(np.asarray(x, dtype=float)) - np.asarray(d["x_mean"], float)) \
        / np.asarray(d["x_std"], float)
    for w, b in zip(ws[:-1], bs[:-1], strict=True):
        h = np.tanh(h @ w + b)
    y = h @ ws[-1] + bs[-1]
    if np.ndim(d["y_mean"]) == 0:
        return y[:, 0] * float(d["y_std"]) + float(d["y_mean"])
    return y * np.asarray(d["y_std"], float) + np.asarray(d["y_mean"], float)


# values the pre-MLP code predicted on these grids (recorded before the change; the paper
# network's are those of the (20, 20) model shipped until issue [fidelity], kept in
# tests/data/paper_nn_20x20.json; the forward model's those of the one shipped until issue
# [fidelity] changed the loads, kept in tests/data/forward_model_pre_fidelity.json)
OLD_PAPER_NN = Path(__file__).resolve().parent / "data" / "paper_nn_20x20.json"
OLD_FORWARD = Path(__file__).resolve().parent / "data" / "forward_model_pre_fidelity.json"
PAPER_FIRST = [-106.7273414841474, -107.58629369652967, -101.76065468985635]
FORWARD_FIRST = [-1.29338626698427, -0.4463811266261867, 0.28992919332407874,
                 1.3826457569426047, -0.20522524243375093, 2.032092483128272]


def test_shipped_models_predict_as_before_bit_for_bit():
    g4, g6 = _grid4(), _grid6()
    net, fm = network.load_shipped(), forward.load_shipped()
    pn = net.predict(g4)
    pf = fm.predict(g6)
    assert pn.shape == (625,) and pf.shape == (729, 6)
    d4 = json.loads(network.shipped_model_path().read_text())
    d6 = json.loads(forward.shipped_model_path().read_text())
    assert np.array_equal(pn, _reference_predict(d4, g4))
    assert np.array_equal(pf, _reference_predict(d6, g6))
    old = network.load(OLD_PAPER_NN)
    assert np.array_equal(old.predict(g4), _reference_predict(json.loads(
        OLD_PAPER_NN.read_text()), g4))
    assert np.allclose(old.predict(g4)[:3], PAPER_FIRST, rtol=1e-12, atol=0)
    old_f = forward.load(OLD_FORWARD)
    assert np.array_equal(old_f.predict(g6), _reference_predict(json.loads(
        OLD_FORWARD.read_text()), g6))
    assert np.allclose(old_f.predict(g6)[0], FORWARD_FIRST, rtol=1e-12, atol=0)
    assert isinstance(net, MLP) and isinstance(fm, MLP)
    assert (fm.dt2, fm.chord) == (d6["dt2"], d6["chord"])


def test_shipped_files_round_trip_exactly():
    for mod in (network, forward):
        text = mod.shipped_model_path().read_text()
        m = mod.load_shipped()
        assert m.to_json() == text
        again = type(m).from_json(m.to_json())
        x = _grid4() if mod is network else _grid6()
        assert np.array_equal(again.predict(x), m.predict(x))


def _reference_fit(X, y, hidden, seed, max_iter, alpha):
    """The fit of network.py / forward.py before the MLP class."""
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.neural_network import MLPRegressor

    xm, xs = X.mean(axis=0), X.std(axis=0)
    xs[xs == 0] = 1.0
    if y.ndim == 1:
        ym, ys = float(y.mean()), float(y.std() or 1.0)
    else:
        ym, ys = y.mean(axis=0), y.std(axis=0)
        ys[ys == 0] = 1.0
    m = MLPRegressor(hidden_layer_sizes=hidden, activation="tanh", solver="lbfgs",
                     max_iter=max_iter, random_state=seed, tol=1e-10, alpha=alpha)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        m.fit((X - xm) / xs, (y - ym) / ys)
    return m.coefs_, m.intercepts_, int(m.n_iter_)


def test_fit_is_the_pre_mlp_fit():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(60, 4))
    y = np.tanh(X @ [1, -0.5, 0.3, 0.2]) * 20
    net = network.fit(X, y, (5, 5), 0, max_iter=200)
    W, B, n = _reference_fit(X, y, (5, 5), 0, 200, 1e-6)
    assert all(np.array_equal(a, b) for a, b in zip(net.weights, W, strict=True))
    assert all(np.array_equal(a, b) for a, b in zip(net.biases, B, strict=True))
    assert net.meta == {"hidden": [5, 5], "seed": 0, "n_iter": n}
    assert isinstance(net.y_mean, float) and net.predict(X).shape == (60,)
    X6 = rng.normal(size=(60, 6))
    Y6 = np.tanh(X6 @ rng.normal(size=(6, 6)))
    fm = forward.fit(X6, Y6, (5, 5), 0, max_iter=200)
    W, B, n = _reference_fit(X6, Y6, (5, 5), 0, 200, 1e-5)
    assert all(np.array_equal(a, b) for a, b in zip(fm.weights, W, strict=True))
    assert fm.meta["n_iter"] == n and fm.predict(X6).shape == (60, 6)
    assert (fm.dt2, fm.chord) == (0.25, 0.612)


def test_generic_mlp_save_load(tmp_path):
    rng = np.random.default_rng(2)
    X = rng.normal(size=(40, 3))
    Y = np.column_stack([X[:, 0] - X[:, 1], np.sin(X[:, 2])])
    m = MLP.fit(X, Y, (4,), seed=3, max_iter=100)
    p = m.save(tmp_path / "m.json")
    back = MLP.load(p)
    assert np.array_equal(back.predict(X), m.predict(X)) and back.predict(X).shape == (40, 2)
    assert back.meta == m.meta


def test_bad_files_give_one_line_errors(tmp_path):
    with pytest.raises(ModelError, match="model file not found"):
        MLP.load(tmp_path / "none.json")
    with pytest.raises(ModelError, match=r"not a biofoil model file \(a JSON list"):
        MLP.from_json("[1, 2]")
    with pytest.raises(ModelError, match=r"not a biofoil forward-model file \(JSONDecodeError"):
        forward.ForwardModel.from_json("{nope", "x.json")
    d = json.loads(network.shipped_model_path().read_text())
    d["weights"][0][0][0] = float("nan")
    p = tmp_path / "nan.json"
    p.write_text(json.dumps(d))
    with pytest.raises(ModelError, match="nan.json: corrupt model file .non-finite") as e:
        network.load(p)
    assert "\n" not in str(e.value)
    d = json.loads(network.shipped_model_path().read_text())
    del d["x_std"]
    with pytest.raises(ModelError, match="corrupt model file .KeyError"):
        network.Network.from_dict(d, "k.json")
    with pytest.raises(ModelError, match="features"):
        network.Network.from_dict({**d, "features": ["a"]}, "f.json")


def test_loading_does_not_import_sklearn():
    code = ("import sys; from biofoil.control import forward, network; "
            "network.load_shipped(); forward.load_shipped(); "
            "assert 'sklearn' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)
