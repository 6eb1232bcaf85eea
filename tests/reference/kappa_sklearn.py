"""Reference values for attn's Cohen's κ and accuracy, from scikit-learn.

Writes kappa_sklearn.json next to this file; tests/e2e/main.rs reads it and checks
attn_core::eval::Confusion against every case.

    python -m venv .venv && .venv/bin/pip install scikit-learn numpy
    .venv/bin/python tests/reference/kappa_sklearn.py

Cases: hand-picked sequences (perfect agreement, chance-level, systematic confusion, a label
never predicted, a prediction never labelled) and random sequences of attention targets with
a known error rate.
"""
import json
import pathlib

import numpy as np
import sklearn
from sklearn.metrics import accuracy_score, cohen_kappa_score

NAMES = ["screen", "sheet", "blocks", "keyboard", "none"]
rng = np.random.RandomState(7)
cases = [
    ("perfect", ["screen", "sheet", "blocks", "none"] * 5, ["screen", "sheet", "blocks", "none"] * 5),
    ("systematic", ["screen"] * 10 + ["sheet"] * 10, ["screen"] * 10 + ["screen"] * 4 + ["sheet"] * 6),
    ("never_predicted", ["screen", "blocks", "sheet", "blocks"] * 4, ["screen", "sheet", "sheet", "sheet"] * 4),
    ("never_labelled", ["screen", "sheet"] * 8, ["screen", "none", "sheet", "sheet"] * 4),
    ("chance", ["screen", "sheet"] * 10, ["screen"] * 5 + ["sheet"] * 5 + ["screen"] * 5 + ["sheet"] * 5),
]
for i, err in enumerate([0.05, 0.2, 0.5]):
    truth = list(rng.choice(NAMES, size=500, p=[0.35, 0.3, 0.15, 0.1, 0.1]))
    pred = [t if rng.rand() > err else rng.choice(NAMES) for t in truth]
    cases.append((f"random_err{err}", truth, pred))

out = {
    "sklearn_version": sklearn.__version__,
    "cases": [
        {
            "name": name,
            "truth": [str(x) for x in truth],
            "predicted": [str(x) for x in pred],
            "kappa": float(cohen_kappa_score(truth, pred)),
            "accuracy": float(accuracy_score(truth, pred)),
        }
        for name, truth, pred in cases
    ],
}
path = pathlib.Path(__file__).with_name("kappa_sklearn.json")
path.write_text(json.dumps(out, indent=1) + "\n")
print(f"wrote {path} ({len(cases)} cases, scikit-learn {sklearn.__version__})")
