"""The packaged FMUs through fmpy, an independent importer (pinned in requirements.txt).

Each shipped FMU must
- validate with no problems (fmpy.validation.validate_fmu: XSD, variable rules, ModelStructure);
- simulate its DefaultExperiment to the checked-in reference result, to the project's agreement
  tolerance (docs/interfaces.md 7: |d| <= 1e-9 max(range, max|x|) + 1e-12 per signal), and pass
  fmpy's own band check (validate_result);
- give the same result as the in-repo Rust master (`hssv cosim`), with the same tolerance;
- save, serialize, deserialize and restore its FMU state mid-run and continue bit for bit;
- refuse a wrong GUID at instantiation.

HssvPlant also flies the maneuver of tests/agreement.rs (tests/reference/HssvPlant_maneuver_in.csv)
through fmpy's `simulate_fmu(input=...)` and the master's `--input`. fmpy 0.3.32 (simulateCS) applies
the inputs before each doStep at the step's start time (Input.apply(time, after_event=True)), held
over the step, so an input row at t shows in the outputs at t + h: "one step late" relative to the
row's own time. The master applies an input table the same way; the test checks both put the
cavitator step of t = 0.05 s into the step [0.05, 0.051] and agree to 1e-9 of each signal's range.

Run from the repository root after `cargo run --release -p fmu-build`:
    .venv/bin/python -m pytest tests/python
"""

import pathlib
import shutil
import subprocess

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu, extract
from fmpy.fmi2 import FMU2Slave
from fmpy.util import read_csv, validate_result
from fmpy.validation import validate_fmu

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_DIR = ROOT / "target" / "fmu"
HSSV = ROOT / "target" / "release" / "hssv"
FMUS = ["HssvLongitudinal", "HssvPlant"]
MANEUVER = ROOT / "tests" / "reference" / "HssvPlant_maneuver_in.csv"
REL = 1e-9


def fmu_path(name):
    path = FMU_DIR / f"{name}.fmu"
    if not path.exists():
        pytest.fail(f"{path} is missing: run `cargo run --release -p fmu-build` first")
    return path


def reference(name):
    return read_csv(ROOT / "tests" / "reference" / f"{name}_out.csv")


def assert_agree(result, ref, what):
    """The agreement rule of docs/interfaces.md 7, on every column the reference has."""
    assert len(result) == len(ref), f"{what}: {len(result)} rows against {len(ref)}"
    worst = 0.0
    for col in ref.dtype.names:
        a = np.asarray(ref[col], dtype=float)
        b = np.asarray(result[col], dtype=float)
        allowance = REL * max(np.ptp(a), np.max(np.abs(a))) + 1e-12
        diff = np.max(np.abs(a - b))
        worst = max(worst, diff)
        assert diff <= allowance, f"{what}: {col} differs by {diff:.3e} (allowed {allowance:.3e})"
    print(f"{what}: max |d| = {worst:e}")


@pytest.mark.parametrize("name", FMUS + ["HssvLpvController", "HssvManeuver"])
def test_validates_with_no_problems(name):
    if name == "HssvLpvController" and not (ROOT / "data" / "controller.json").exists():
        pytest.skip("no synthesized controller (data/controller.json) in this checkout")
    problems = validate_fmu(str(fmu_path(name)))
    assert problems == [], "\n".join(problems)


@pytest.mark.parametrize("name", FMUS)
def test_default_experiment_matches_the_reference(name):
    ref = reference(name)
    md = read_model_description(str(fmu_path(name)))
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    result = simulate_fmu(str(fmu_path(name)), fmi_type="CoSimulation", output=outputs)
    assert_agree(result, ref, f"fmpy vs reference ({name})")
    assert validate_result(result, ref) == 0.0


def test_maneuver_default_experiment_matches_the_reference():
    """fmpy accumulates its time by repeated addition; the maneuver snaps to its breakpoints, so the
    steps of the reference maneuver land on the same communication points."""
    ref = reference("HssvManeuver")
    md = read_model_description(str(fmu_path("HssvManeuver")))
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    result = simulate_fmu(str(fmu_path("HssvManeuver")), fmi_type="CoSimulation", output=outputs,
                          output_interval=float(md.defaultExperiment.stepSize))
    assert_agree(result, ref, "fmpy vs reference (HssvManeuver)")


@pytest.mark.parametrize("name", FMUS)
def test_fmpy_and_the_in_repo_master_agree(name, tmp_path):
    if not HSSV.exists():
        pytest.fail(f"{HSSV} is missing: run `cargo build --release` first")
    out = tmp_path / "master.csv"
    subprocess.run([str(HSSV), "cosim", str(fmu_path(name)), "--output", str(out)], check=True)
    master = read_csv(out)
    md = read_model_description(str(fmu_path(name)))
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    result = simulate_fmu(str(fmu_path(name)), fmi_type="CoSimulation", output=outputs)
    assert_agree(result, master, f"fmpy vs master ({name})")


@pytest.mark.parametrize("name", FMUS)
def test_fmu_state_round_trip_continues_bit_for_bit(name, tmp_path):
    md = read_model_description(str(fmu_path(name)))
    unzipdir = extract(str(fmu_path(name)), unzipdir=str(tmp_path / "unzipped"))
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    h = float(md.defaultExperiment.stepSize)  # fmpy 0.3.32 keeps the attribute as a string
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="roundtrip")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    t = 0.0
    for _ in range(100):
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
    state = fmu.getFMUstate()
    data = fmu.serializeFMUstate(state)
    t_saved = t
    for _ in range(50):
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
    direct = fmu.getReal(outputs)
    restored = fmu.deSerializeFMUstate(data)
    fmu.setFMUstate(restored)
    t = t_saved
    for _ in range(50):
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
    again = fmu.getReal(outputs)
    assert [x.hex() for x in direct] == [x.hex() for x in again]
    # Corrupt bytes are refused, not trusted.
    corrupt = bytearray(data)
    corrupt[len(corrupt) // 2] ^= 0x01
    with pytest.raises(Exception):
        fmu.deSerializeFMUstate(bytes(corrupt))
    fmu.freeFMUstate(state)
    fmu.freeFMUstate(restored)
    fmu.freeInstance()


@pytest.mark.parametrize("name", FMUS)
def test_a_wrong_guid_is_refused(name, tmp_path):
    md = read_model_description(str(fmu_path(name)))
    unzipdir = extract(str(fmu_path(name)), unzipdir=str(tmp_path / "unzipped"))
    fmu = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=unzipdir,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="wrong")
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmu.instantiate()
    fmu.freeLibrary()
    shutil.rmtree(unzipdir, ignore_errors=True)


def master_run(name, tmp_path, *args):
    if not HSSV.exists():
        pytest.fail(f"{HSSV} is missing: run `cargo build --release` first")
    out = tmp_path / "master.csv"
    subprocess.run([str(HSSV), "cosim", str(fmu_path(name)), "--output", str(out), *args], check=True)
    return read_csv(out)


def test_the_plant_maneuver_agrees_between_fmpy_and_the_master(tmp_path):
    name = "HssvPlant"
    signals = read_csv(MANEUVER)
    md = read_model_description(str(fmu_path(name)))
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    result = simulate_fmu(str(fmu_path(name)), fmi_type="CoSimulation", input=signals, output=outputs)
    master = master_run(name, tmp_path, "--input", str(MANEUVER))
    assert_agree(result, master, "fmpy vs master (HssvPlant maneuver)")
    # The maneuver planes (the case the equilibrium DefaultExperiment never reaches).
    assert np.count_nonzero(result["planing_force"] > 0.0) > 50
    # Both apply the input row of t = 0.05 s (the cavitator step) to the step that starts there:
    # the actuator (a lag, no feedthrough) is still at trim at 0.05 s and has moved at 0.051 s.
    for what, run in (("fmpy", result), ("master", master)):
        k = int(np.flatnonzero(np.isclose(run["time"], 0.05))[0])
        act = run["delta_c_pitch_act"]
        assert act[k] == act[0], f"{what}: the step showed before it was applied"
        assert act[k + 1] > act[k] + 1e-4, f"{what}: the step at 0.05 s was not applied to [0.05, 0.051]"
    worst = max(float(np.max(np.abs(np.asarray(result[c], float) - np.asarray(master[c], float))))
                for c in master.dtype.names)
    print(f"HssvPlant maneuver: fmpy vs master max |d| = {worst:e}")
