"""Fly the packaged FMUs with fmpy, the independent importer (pinned in tests/python/requirements.txt).

    cargo run --release -p fmu-build
    .venv/bin/python examples/fmpy_open_loop.py

1. HssvLongitudinal: the DefaultExperiment (open loop from trim, w0 = 0.1 m/s) diverges into
   tail-slap; fmpy's result is compared with the reference result shipped inside the FMU.
2. HssvPlant: a rudder doublet (delta_f2 = -delta_f4) from the trimmed state, applied through fmpy's
   input interface (fmpy applies an input at the start of each step: a step at t shows in the
   response from t + h on).
"""

import pathlib
import zipfile

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.util import read_csv, validate_result

ROOT = pathlib.Path(__file__).resolve().parents[1]
FMU_DIR = ROOT / "target" / "fmu"

longitudinal = FMU_DIR / "HssvLongitudinal.fmu"
result = simulate_fmu(str(longitudinal))
with zipfile.ZipFile(longitudinal) as z:
    z.extract("extra/org.fmi-standard.fmi-ls-ref/HssvLongitudinal_out.csv", "/tmp/hssv_ref")
reference = read_csv("/tmp/hssv_ref/extra/org.fmi-standard.fmi-ls-ref/HssvLongitudinal_out.csv")
print("HssvLongitudinal: max |theta| = %.2f deg, band check against the shipped reference: %s"
      % (np.degrees(np.max(np.abs(result["theta"]))),
         "pass" if validate_result(result, reference) == 0.0 else "FAIL"))

plant = FMU_DIR / "HssvPlant.fmu"
# Every input at its start value (the trim at 75 m/s, sigma = 0.03), plus the doublet on the rudder.
inputs = [v for v in read_model_description(str(plant)).modelVariables if v.causality == "input"]
t = np.array([0.0, 0.05, 0.05, 0.1, 0.1, 0.15, 0.15, 0.3])
doublet = np.array([0.0, 0.0, 0.005, 0.005, -0.005, -0.005, 0.0, 0.0])
signals = np.zeros(len(t), dtype=[("time", np.float64)] + [(v.name, np.float64) for v in inputs])
signals["time"] = t
for v in inputs:
    signals[v.name] = float(v.start)
signals["delta_f2"] += doublet
signals["delta_f4"] -= doublet
result = simulate_fmu(str(plant), input=signals, output=["r", "beta", "p", "phi"], stop_time=0.3)
print("HssvPlant rudder doublet: peak yaw rate %.3f rad/s, peak sideslip %.4f rad, peak roll rate %.3f rad/s"
      % (np.max(np.abs(result["r"])), np.max(np.abs(result["beta"])), np.max(np.abs(result["p"]))))
