"""The closed loop (plant + LPV controller) through fmpy, against the in-repo master.

- examples/fmpy_closed_loop.py flies the reference maneuver with fmpy's FMU2Slave API in the
  master's Gauss-Seidel order: the trajectories must agree with `hssv fly` to docs/interfaces.md 7
  (|d| <= 1e-9 max(range, max|x|) + 1e-12 per signal).
- The SSP (plant, controller and the maneuver FMU) in fmpy's SSP master, libcosim and Ecos:
  tests/python/test_ssp_tools.py.

Run after `cargo run --release -p fmu-build` (which needs data/controller.json):
    .venv/bin/python -m pytest tests/python/test_closed_loop.py
"""

import importlib.util
import pathlib
import subprocess

import numpy as np
import pytest
from fmpy.util import read_csv

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_DIR = ROOT / "target" / "fmu"
HSSV = ROOT / "target" / "release" / "hssv"
REFERENCE = ROOT / "examples" / "scenarios" / "reference.toml"
REL = 1e-9

spec = importlib.util.spec_from_file_location("fmpy_closed_loop", ROOT / "examples" / "fmpy_closed_loop.py")
closed_loop = importlib.util.module_from_spec(spec)
spec.loader.exec_module(closed_loop)


@pytest.fixture(scope="module")
def fmus():
    plant, controller = FMU_DIR / "HssvPlant.fmu", FMU_DIR / "HssvLpvController.fmu"
    if not (ROOT / "data" / "controller.json").exists():
        pytest.skip("no synthesized controller (data/controller.json) in this checkout")
    for f in (plant, controller, HSSV):
        if not f.exists():
            pytest.fail(f"{f} is missing: run `cargo run --release -p fmu-build` and `cargo build --release`")
    return plant, controller


def master_fly(scenario, out):
    subprocess.run([str(HSSV), "fly", str(scenario), "--out", str(out)], check=True,
                   stdout=subprocess.DEVNULL)
    return read_csv(out / "results.csv")


def assert_agree(a, b, what, columns=None):
    assert len(a) == len(b), f"{what}: {len(a)} rows against {len(b)}"
    for col in columns or [c for c in b.dtype.names if c in a.dtype.names]:
        x, y = np.asarray(a[col], float), np.asarray(b[col], float)
        allowance = REL * max(np.ptp(y), np.max(np.abs(y))) + 1e-12
        diff = np.max(np.abs(x - y))
        assert diff <= allowance, f"{what}: {col} differs by {diff:.3e} (allowed {allowance:.3e})"


def test_fmpy_flies_the_reference_maneuver_like_the_master(fmus, tmp_path):
    plant, controller = fmus
    master = master_fly(REFERENCE, tmp_path / "master")
    fmpy_run = closed_loop.fly(REFERENCE, plant, controller, tmp_path / "fmpy")
    common = [c for c in fmpy_run.dtype.names if c in master.dtype.names]
    assert len(common) > 30, common
    assert_agree(fmpy_run, master, "fmpy loop vs master (Gauss-Seidel)", common)
