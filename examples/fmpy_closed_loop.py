"""The closed loop in Python: HssvPlant.fmu and HssvLpvController.fmu instantiated with fmpy's own
API (FMU2Slave), stepped and connected here, flying a scenario file of examples/scenarios/.

    cargo run --release -p fmu-build
    .venv/bin/python examples/fmpy_closed_loop.py examples/scenarios/reference.toml

The loop reproduces the in-repo master's Gauss-Seidel order exactly (src/cosim/master.rs), so the
two give the same trajectories to the project's agreement tolerance (docs/interfaces.md 7):
- communication points t_k = k h, the last one the stop time;
- initialization: start values of non-inputs before fmi2EnterInitializationMode, of inputs after
  it, then the scenario inputs at t = 0; connected inputs from the sources' initial outputs, plant
  first; then fmi2ExitInitializationMode;
- each step [t, t + h]: the plant gets the scenario inputs at t (thrust, sigma) and the
  controller's latest deflections, steps; then the controller gets the scenario inputs at t
  (references, sigma) and the plant's new outputs (p, q, r, V, V_dot at t + h), steps.
So the measured rates reach the controller without delay and its commands reach the plant one step
later. (fmpy's simulate_fmu, by contrast, drives one FMU and applies its inputs one step late.)
"""

import pathlib
import sys
import tomllib

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

ROOT = pathlib.Path(__file__).resolve().parents[1]


class Signal:
    """A scenario input: steps (piecewise constant, 0 before the first pair) or ramps (piecewise
    linear, held beyond the ends), evaluated as the master's input table does."""

    def __init__(self, pairs, stepped):
        pts = [(0.0, 0.0)] if stepped else []
        last = 0.0
        for t, v in pairs:
            if stepped:
                pts.append((t, last))
            pts.append((t, v))
            last = v
        self.t = [p[0] for p in pts]
        self.v = [p[1] for p in pts]

    def __call__(self, t):
        i = int(np.searchsorted(self.t, t, side="right")) - 1
        if i < 0:
            return self.v[0]
        if i + 1 >= len(self.t):
            return self.v[i]
        t0, t1 = self.t[i], self.t[i + 1]
        return self.v[i] + (self.v[i + 1] - self.v[i]) * (t - t0) / (t1 - t0)


def load_scenario(path):
    with open(path, "rb") as f:
        s = tomllib.load(f)
    inputs = s.get("inputs", {})
    if "csv" in inputs:
        raise NotImplementedError("CSV inputs are not supported by this script")
    signals = {n: Signal(p, True) for n, p in inputs.get("steps", {}).items()}
    signals.update({n: Signal(p, False) for n, p in inputs.get("ramps", {}).items()})
    return s, signals


class Unit:
    """One FMU instance with its variables by name."""

    def __init__(self, fmu_path, name, tmpdir):
        md = read_model_description(str(fmu_path))
        self.md = md
        self.vars = {v.name: v for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu_path), unzipdir=str(tmpdir / name)),
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.inputs = [v.name for v in md.modelVariables if v.causality == "input"]
        self.outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
        self.out_vr = [self.vars[n].valueReference for n in self.outputs]
        self.values = {}

    def set(self, name, value):
        v = self.vars[name]
        if v.type == "Real":
            self.fmu.setReal([v.valueReference], [float(value)])
        elif v.type == "Integer":
            self.fmu.setInteger([v.valueReference], [int(value)])
        elif v.type == "Boolean":
            self.fmu.setBoolean([v.valueReference], [bool(value)])

    def refresh(self):
        self.values = dict(zip(self.outputs, self.fmu.getReal(self.out_vr)))


def fly(scenario_path, plant_fmu, controller_fmu, tmpdir):
    """Flies a scenario; returns a structured array with time and every output, named like the
    master's CSV (`plant.x`, `controller.y`)."""
    s, signals = load_scenario(scenario_path)
    run = s["run"]
    h, stop = run.get("step", 1e-3), run["stop_time"]
    if run.get("order", "gauss-seidel") != "gauss-seidel":
        raise NotImplementedError("this script mirrors the Gauss-Seidel order")
    tmpdir = pathlib.Path(tmpdir)
    units = [Unit(plant_fmu, "plant", tmpdir), Unit(controller_fmu, "controller", tmpdir)]
    starts = s.get("start", {})
    # Links by name: every input fed by the equally named output of the other unit.
    links = [[(1 - u, n) for n in units[u].inputs if n in units[1 - u].outputs] for u in range(2)]
    external = [[n for n in units[u].inputs if n in signals and all(n != l[1] for l in links[u])]
                for u in range(2)]

    n = int(round(stop / h)) if abs(stop / h - round(stop / h)) <= 1e-9 * max(stop / h, 1) else int(np.ceil(stop / h))
    grid = [k * h for k in range(n)] + [stop]
    for u, unit in enumerate(units):
        unit.fmu.setupExperiment(startTime=0.0, stopTime=stop)
        own = starts.get(unit.fmu.instanceName, {})
        for name, value in own.items():
            if name not in unit.inputs:
                unit.set(name, value)
        unit.fmu.enterInitializationMode()
        for name, value in own.items():
            if name in unit.inputs:
                unit.set(name, value)
        for name in external[u]:
            unit.set(name, signals[name](0.0))
    for u, unit in enumerate(units):
        for src, name in links[u]:
            units[src].refresh()
            unit.set(name, units[src].values[name])
    for unit in units:
        unit.fmu.exitInitializationMode()
    for unit in units:
        unit.refresh()

    columns = ["time"] + [f"{unit.fmu.instanceName}.{o}" for unit in units for o in unit.outputs]
    rows = []

    def record(t):
        rows.append(tuple([t] + [unit.values[o] for unit in units for o in unit.outputs]))

    record(0.0)
    for t, t_next in zip(grid[:-1], grid[1:]):
        for u, unit in enumerate(units):
            for name in external[u]:
                unit.set(name, signals[name](t))
            for src, name in links[u]:
                unit.set(name, units[src].values[name])
            unit.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=t_next - t)
            unit.refresh()
        record(t_next)
    for unit in units:
        unit.fmu.terminate()
        unit.fmu.freeInstance()
    return np.array(rows, dtype=[(c, np.float64) for c in columns])


def main():
    import tempfile

    scenario = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ROOT / "examples/scenarios/reference.toml")
    with tempfile.TemporaryDirectory() as tmp:
        result = fly(scenario, ROOT / "target/fmu/HssvPlant.fmu", ROOT / "target/fmu/HssvLpvController.fmu", tmp)
    for axis in "pqr":
        y = result[f"plant.{axis}"]
        print(f"{axis}: max {np.max(y):+.4f} rad/s, min {np.min(y):+.4f} rad/s")
    print(f"{len(result)} rows to t = {result['time'][-1]:.3f} s; time in planing "
          f"{np.count_nonzero(result['plant.planing_force'] != 0) * (result['time'][1] - result['time'][0]):.3f} s")


if __name__ == "__main__":
    main()
