"""The closed loop (plant + LPV controller) through fmpy, against the in-repo master.

- examples/fmpy_closed_loop.py flies the reference maneuver with fmpy's FMU2Slave API in the
  master's Gauss-Seidel order: the trajectories must agree with `hssv fly` to interfaces.md 7
  (|d| <= 1e-9 max(range, max|x|) + 1e-12 per signal).
- target/fmu/HssvClosedLoop.ssp is read by fmpy's SSD reader (with schema validation) and flown by
  fmpy's SSP master (simulate_ssp), which steps all components before it copies connections
  (Jacobi order, links one step late, connected inputs 0 at the first step, rows labelled with the
  step's start time but holding the values at its end): compared with `hssv fly` in Jacobi order
  with the time column shifted by one step. Its system inputs (the references) are copied to the
  controller after each step like every connection, so they are fed one step early to land on the
  same step as the master's.

Run after `cargo run --release -p fmu-build` (which needs data/controller.json):
    .venv/bin/python -m pytest tests/python/test_closed_loop.py
"""

import importlib.util
import pathlib
import subprocess

import numpy as np
import pytest
from fmpy.ssp.ssd import read_ssd
from fmpy.ssp.simulation import simulate_ssp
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


def test_fmpy_reads_the_ssp(fmus):
    ssd = read_ssd(str(FMU_DIR / "HssvClosedLoop.ssp"), validate=True)
    names = sorted(e.name for e in ssd.system.elements)
    assert names == ["controller", "plant"]
    pairs = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    for ch in ["delta_c_pitch", "delta_c_yaw", "delta_f1", "delta_f2", "delta_f3", "delta_f4"]:
        assert ("controller", ch, "plant", ch) in pairs
    for y in ["p", "q", "r", "V"]:
        assert ("plant", y, "controller", y) in pairs
    # sigma and thrust are parameters of the set, never connectors (interfaces.md 7).
    assert not any(c.endConnector in ("sigma", "thrust") for c in ssd.system.connections)
    params = {p.name for p in ssd.system.parameterBindings[0].parameterValues[0].parameters}
    assert {"plant.sigma", "plant.thrust", "controller.sigma"} <= params


def test_fmpy_ssp_master_flies_the_reference_maneuver_like_the_master_in_jacobi_order(fmus, tmp_path):
    text = REFERENCE.read_text().replace('order = "gauss-seidel"', 'order = "jacobi"')
    assert 'order = "jacobi"' in text
    jacobi = tmp_path / "reference_jacobi.toml"
    jacobi.write_text(text)
    master = master_fly(jacobi, tmp_path / "master")
    scenario, signals = closed_loop.load_scenario(REFERENCE)
    h, stop = scenario["run"]["step"], scenario["run"]["stop_time"]
    ssp = FMU_DIR / "HssvClosedLoop.ssp"
    ssd = read_ssd(str(ssp))
    parameter_set = ssd.system.parameterBindings[0].parameterValues[0]
    # Each system input reaches the controller one step after it is sampled: sample it one step
    # ahead. simulate_ssp accumulates its time by repeated addition (1.2999999999999676 for 1300
    # steps of 1 ms), so sample at the exact grid time k h the master uses, or a step edge lands one
    # step apart.
    inputs = {name: (lambda t, f=signals[name]: f(round(t / h + 1) * h)) if name in signals else (lambda t: 0.0)
              for name in ("p_ref", "q_ref", "r_ref")}
    result = simulate_ssp(str(ssp), stop_time=stop, step_size=h, parameter_set=parameter_set, input=inputs)
    # simulate_ssp's row k holds the values at the end of step k: master row k + 1.
    n = min(len(result), len(master) - 1)
    shifted = master[1:n + 1]
    # The instances' signals (the reference columns are bookkeeping of each master, sampled differently).
    columns = [c for c in result.dtype.names if c.startswith(("plant.", "controller.")) and c in master.dtype.names]
    assert {"plant.p", "plant.q", "plant.r", "controller.delta_f1"} <= set(columns), columns
    assert_agree(result[:n], shifted, "fmpy SSP master vs master (Jacobi, shifted)", columns)
