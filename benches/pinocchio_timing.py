"""Pinocchio timings on the Panda arm (fingers locked), for side-by-side comparison with
`cargo bench --bench dynamics` in the same run (benches/dynamics_vs_pinocchio.sh).

Calls go through Pinocchio's Python bindings, so each figure includes the binding overhead
(argument conversion). The PyPI bindings (pin 4.1.0) do not expose the second-order RNEA
derivatives, so that comparison can only quote the C++ figure measured on this machine.
Run inside the interop venv: `. tests/interop/env.sh && python benches/pinocchio_timing.py`.
"""

import json
import sys
import timeit
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "interop"))
from conftest import example_robot_data_dir  # noqa: E402

PANDA_ARM = [f"panda_joint{i}" for i in range(1, 8)]


def panda_model() -> pin.Model:
    urdf = example_robot_data_dir() / "panda_description" / "urdf" / "panda.urdf"
    full = pin.buildModelFromUrdf(str(urdf))
    locked = [full.getJointId(full.names[j]) for j in range(1, full.njoints) if full.names[j] not in PANDA_ARM]
    return pin.buildReducedModel(full, locked, pin.neutral(full))


def median_us(stmt, number: int = 20000, repeat: int = 7) -> float:
    runs = timeit.repeat(stmt, number=number, repeat=repeat)
    return float(np.median(runs)) / number * 1e6


def main() -> None:
    model = panda_model()
    data = model.createData()
    rng = np.random.default_rng(7)
    q = pin.randomConfiguration(model)
    v, a = rng.uniform(-2, 2, model.nv), rng.uniform(-5, 5, model.nv)
    results = {
        "rnea": median_us(lambda: pin.rnea(model, data, q, v, a)),
        "computeRNEADerivatives": median_us(lambda: pin.computeRNEADerivatives(model, data, q, v, a)),
    }
    print(json.dumps({"robot": "panda (7 arm joints, fingers locked)", "median_us": results}, indent=2))


if __name__ == "__main__":
    main()
