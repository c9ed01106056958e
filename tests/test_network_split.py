"""The network's held-out set is held out by case (issue [fidelity] 6): a case and its mirror
fall on the same side, and the report names both sides."""

import csv

import numpy as np

from biofoil.control import network
from biofoil.defaults import DATA_DIR

TABLE = DATA_DIR / "paper_sweep_cases.csv"


def _mirror_pairs():
    with TABLE.open(newline="") as fh:
        return [(r["case_id"], r["mirrored_from"]) for r in csv.DictReader(fh)
                if r["mirrored_from"]]


def test_groups_put_a_case_and_its_mirror_together():
    X, y, digest, groups = network.training_cases(TABLE)
    assert (X.shape[0], y.shape[0], groups.shape[0]) == (343, 343, 343)
    assert digest == network.training_table(TABLE)[2]
    # every row's mirror is in the table; mirrored rows carry their source's group
    key = {tuple(np.round(np.append(x, t), 9)): g for x, t, g in zip(X, y, groups, strict=True)}
    for x, t, g in zip(X, y, groups, strict=True):
        assert key[tuple(np.round(-np.append(x, t), 9) + 0.0)] == g


def test_train_reports_a_split_by_case():
    net, rep = network.train(TABLE)
    train, held = set(rep["train_cases"]), set(rep["heldout_cases"])
    assert not train & held
    assert len(train) + len(held) == 343
    assert 0.15 < len(held) / 343 < 0.25
    for case, source in _mirror_pairs():           # never one side each
        assert (case in held) == (source in held), case
    assert rep["heldout_rms_deg"] == rep["chosen_held_out"]["rms_deg"]
    assert rep["chosen_held_out"]["n"] == len(held)
    assert rep["heldout_rms_deg"] < 1.0           # the paper: "better than 1 deg"


def test_no_held_out_row_has_its_mirror_image_in_training():
    """By value, from cases.csv itself (not through the grouping): the negated feature and
    target vector of every held-out case is not a training case."""
    _, rep = network.train(TABLE)
    cols = [*network.FEATURES, network.TARGET]
    with TABLE.open(newline="") as fh:
        vec = {r["case_id"]: np.round([float(r[k]) for k in cols], 9)
               for r in csv.DictReader(fh)}
    train = {tuple(vec[c]) for c in rep["train_cases"]}
    for c in rep["heldout_cases"]:
        assert tuple(-vec[c] + 0.0) not in train, c
