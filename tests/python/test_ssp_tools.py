"""The closed loop's SSP and the three FMUs in independent importers: fmpy's SSP master, libcosim
(libcosimpy) and Ecos (ecospy), each against the in-repo master (src/cosim/) in the tool's
coupling order, to docs/interfaces.md 7 (|d| <= 1e-9 max(range, max|x|) + 1e-12 per signal).

Coupling orders, measured on these FMUs (README, "Other tools"):
- fmpy's simulate_ssp: Jacobi, connected inputs 0 at the first step, row k labelled with the step's
  start time but holding the values at its end -> `hssv cosim --order jacobi`, shifted one row.
  It flies HssvClosedLoop_fmpy.ssp (thrust and sigma held: the plant refuses sigma = 0).
- libcosim and Ecos: Jacobi with the connected inputs set from the initial outputs at
  initialization -> `hssv cosim --order jacobi-init`, same rows.
- Ecos copies the connections right after each step, before its values can be read (measured:
  after a step its controller.V already equals plant.V at the step's end), so the controller's
  outputs it reports include the direct feedthrough of the next step's V and sigma (about 1e-6
  rad); they are compared with a looser bound, while the plant's signals, which the commands
  drive, match exactly.
- OMSimulator is not run: its PyPI package (omsimulator 3.0.0.post198) is an sdist whose build
  downloads a prebuilt binary from build.openmodelica.org (unreachable here) and Debian has no
  package; the test checks that the SSD carries the `org.openmodelica` fixed-step annotation in
  the format OMSimulator writes.

The in-repo runs use exactly the SSD's components (in its order), connections and parameter sets.
Run after `cargo run --release -p fmu-build` and `cargo build --release`.
"""

import pathlib
import subprocess
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy.util import read_csv

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_DIR = ROOT / "target" / "fmu"
HSSV = ROOT / "target" / "release" / "hssv"
SSP = FMU_DIR / "HssvClosedLoop.ssp"
SSP_FMPY = FMU_DIR / "HssvClosedLoop_fmpy.ssp"
REL = 1e-9
STEP, STOP = 1e-3, 2.5
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
}


@pytest.fixture(scope="module", autouse=True)
def built():
    if not (ROOT / "data" / "controller.json").exists():
        pytest.skip("no synthesized controller (data/controller.json) in this checkout")
    for f in (SSP, SSP_FMPY, HSSV):
        if not f.exists():
            pytest.fail(f"{f} is missing: run `cargo run --release -p fmu-build` and `cargo build --release`")


def system(ssp):
    """(components [(name, fmu file name)], connections [(a, x, b, y)], parameters {c.p: text})."""
    with zipfile.ZipFile(ssp) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    sys_ = root.find("ssd:System", NS)
    assert sys_.find("ssd:Connectors", NS) is None, "no system-level connectors (libcosim, Ecos)"
    components, parameters = [], {}
    for c in sys_.iterfind("ssd:Elements/ssd:Component", NS):
        components.append((c.get("name"), pathlib.Path(c.get("source")).name))
        for p in c.iterfind(".//ssv:Parameter", NS):
            value = p[0].get("value")
            parameters[f"{c.get('name')}.{p.get('name')}"] = value
    connections = [(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
                   for c in sys_.iterfind("ssd:Connections/ssd:Connection", NS)]
    return components, connections, parameters


def master(ssp, order, tmp_path):
    """The in-repo master on the SSD's components, connections and parameters."""
    components, connections, parameters = system(ssp)
    out = tmp_path / f"master_{ssp.stem}_{order}.csv"
    cmd = [str(HSSV), "cosim", *[f"{n}={FMU_DIR / f}" for n, f in components], "--no-auto-connect",
           "--order", order, "--stop-time", str(STOP), "--step", str(STEP), "-o", str(out)]
    for a, x, b, y in connections:
        cmd += ["--connect", f"{a}.{x}={b}.{y}"]
    for k, v in parameters.items():
        cmd += ["--start", f"{k}={v}"]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return read_csv(out)


def agree(columns, master_rows, what, rel=REL):
    """Every column of `columns` (name -> array) equals the master's; returns the worst ratio."""
    worst = 0.0
    for name, x in columns.items():
        y = np.asarray(master_rows[name], float)
        x = np.asarray(x, float)
        assert len(x) == len(y), f"{what}: {name} has {len(x)} rows against {len(y)}"
        allowance = rel * max(np.ptp(y), np.max(np.abs(y))) + 1e-12
        diff = np.max(np.abs(x - y))
        assert diff <= allowance, f"{what}: {name} differs by {diff:.3e} (allowed {allowance:.3e})"
        worst = max(worst, diff / allowance)
    print(f"{what}: {len(columns)} signals, worst |d| / allowance = {worst:.2e}")
    return worst


def test_the_ssp_connects_components_only_and_carries_the_annotations():
    components, connections, parameters = system(SSP)
    assert [n for n, _ in components] == ["plant", "controller", "maneuver"]
    pairs = set(connections)
    for ch in ["delta_c_pitch", "delta_c_yaw", "delta_f1", "delta_f2", "delta_f3", "delta_f4"]:
        assert ("controller", ch, "plant", ch) in pairs
    for y in ["p", "q", "r", "V", "V_dot"]:
        assert ("plant", y, "controller", y) in pairs
    for s in ["p_ref", "q_ref", "r_ref", "sigma"]:
        assert ("maneuver", s, "controller", s) in pairs
    assert ("maneuver", "thrust", "plant", "thrust") in pairs and ("maneuver", "sigma", "plant", "sigma") in pairs
    assert "maneuver.thrust0" in parameters and parameters["plant.V0"] == "75.0"
    with zipfile.ZipFile(SSP) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
        assert {f"resources/{f}" for _, f in components} <= set(z.namelist())
    ann = root.find("ssd:System/ssd:Annotations/ssc:Annotation", NS)
    assert ann is not None and ann.get("type") == "org.openmodelica"
    assert "FixedStepMaster" in ET.tostring(ann).decode()
    from fmpy.ssp.ssd import read_ssd
    read_ssd(str(SSP), validate=True)  # the SSP 1.0 schema (annotations are lax)
    # The fmpy variant holds thrust and sigma instead of connecting them.
    _, fconn, fparams = system(SSP_FMPY)
    assert not any(y in ("thrust", "sigma") for _, _, _, y in fconn)
    assert {"plant.thrust", "plant.sigma", "controller.sigma"} <= set(fparams)


def test_fmpy_ssp_master_flies_the_ssp_like_the_master_in_jacobi_order(tmp_path):
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssd, ParameterSet, Parameter
    ssd = read_ssd(str(SSP_FMPY), validate=True)
    assert sorted(e.name for e in ssd.system.elements) == ["controller", "maneuver", "plant"]
    _, _, parameters = system(SSP_FMPY)
    pset = ParameterSet(name="default")
    for k, v in parameters.items():
        p = Parameter(name=k)
        p.value = v
        pset.parameters.append(p)
    result = simulate_ssp(str(SSP_FMPY), stop_time=STOP, step_size=STEP, parameter_set=pset)
    ref = master(SSP_FMPY, "jacobi", tmp_path)
    # simulate_ssp's row k holds the values at the end of step k: master row k + 1.
    n = min(len(result), len(ref) - 1)
    assert n >= round(STOP / STEP) - 1
    # The time column is the documented shift; parameter connectors are not recorded by the master.
    names = [c for c in result.dtype.names if c != "time" and c in ref.dtype.names]
    assert {"plant.p", "plant.q", "plant.r", "controller.delta_f1", "maneuver.q_ref"} <= set(names)
    agree({c: result[c][:n] for c in names}, ref[1:n + 1], "fmpy SSP master vs master (jacobi, shifted)")


def libcosim_run(execution, steps):
    """Steps a libcosim execution, recording every output of every slave after each step."""
    from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
    from libcosimpy.CosimObserver import CosimObserver
    obs = CosimObserver.create_last_value()
    execution.add_observer(obs)
    outs = {}
    for info in execution.slave_infos():
        name = info.name.decode()
        vs = [v for v in execution.slave_variables(info.index)
              if v.causality == CosimVariableCausality.OUTPUT.value and v.type == CosimVariableType.REAL.value]
        outs[name] = (info.index, [v.reference for v in vs], [v.name.decode() for v in vs])
    rows = {f"{s}.{n}": [] for s, (_, _, names) in outs.items() for n in names}
    for _ in range(steps):
        assert execution.step(), "libcosim step failed"
        for s, (i, refs, names) in outs.items():
            for n, v in zip(names, obs.last_real_values(i, refs)):
                rows[f"{s}.{n}"].append(v)
    return rows


def test_libcosim_flies_the_ssp_like_the_master_in_jacobi_init_order(tmp_path):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(SSP))  # the step comes from the OSP annotation
    assert ex.num_slaves() == 3
    rows = libcosim_run(ex, round(STOP / STEP))
    ref = master(SSP, "jacobi-init", tmp_path)
    assert len(rows) > 35
    agree(rows, ref[1:], "libcosim vs master (jacobi-init)")


def ecos_run(sim, names, steps):
    rows = {n: [] for n in names}
    for _ in range(steps):
        sim.step()
        for n in names:
            rows[n].append(sim.get_real(n.replace(".", "::", 1)))
    return rows


def test_ecos_flies_the_ssp_like_the_master_in_jacobi_init_order(tmp_path):
    from ecospy import EcosSimulation
    ref = master(SSP, "jacobi-init", tmp_path)
    names = [c for c in ref.dtype.names if c != "time"]
    with EcosSimulation(step_size=STEP, ssp_path=str(SSP)) as sim:
        assert sim.init(parameter_set="default")
        rows = ecos_run(sim, names, round(STOP / STEP))
        sim.terminate()
    exact = {n: v for n, v in rows.items() if not n.startswith("controller.")}
    assert len(exact) > 30
    agree(exact, ref[1:], "Ecos vs master (jacobi-init): plant and maneuver")
    # Read after Ecos copied the next step's V and sigma into the controller (direct feedthrough).
    agree({n: v for n, v in rows.items() if n.startswith("controller.")}, ref[1:],
          "Ecos vs master (jacobi-init): controller, read after the next inputs", rel=1e-5)


def reference_of(fmu_id):
    with zipfile.ZipFile(FMU_DIR / f"{fmu_id}.fmu") as z:
        path = pathlib.Path("/tmp") / f"hssv_ref_{fmu_id}.csv"
        path.write_bytes(z.read(f"extra/org.fmi-standard.fmi-ls-ref/{fmu_id}_out.csv"))
    return read_csv(path)


@pytest.mark.parametrize("fmu_id", ["HssvPlant", "HssvLpvController", "HssvManeuver"])
def test_libcosim_and_ecos_run_each_fmu_alone_like_its_reference_result(fmu_id):
    from ecospy import EcosSimulation, EcosSimulationStructure
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave
    ref = reference_of(fmu_id)
    steps = len(ref) - 1
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_step_size(round(STEP * 1e9))
    ex.add_local_slave(CosimLocalSlave(fmu_path=str(FMU_DIR / f"{fmu_id}.fmu"), instance_name="m"))
    rows = {k.split(".", 1)[1]: v for k, v in libcosim_run(ex, steps).items()}
    agree(rows, ref[1:], f"libcosim vs reference ({fmu_id})")
    structure = EcosSimulationStructure()
    structure.add_model("m", str(FMU_DIR / f"{fmu_id}.fmu"))
    names = [f"m.{c}" for c in ref.dtype.names if c != "time"]
    with EcosSimulation(step_size=STEP, structure=structure) as sim:
        assert sim.init()
        rows = {k.split(".", 1)[1]: v for k, v in ecos_run(sim, names, steps).items()}
        sim.terminate()
    agree(rows, ref[1:], f"Ecos vs reference ({fmu_id})")
