"""One FMU instance of either FMI version behind the calls a test master makes (fmpy's
FMU2Slave or FMU3Slave), by variable name."""
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave


class Unit:
    """One FMU of either version behind the calls a master needs."""

    def __init__(self, path, tag):
        md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.types = {v.name: v.type for v in md.modelVariables}
        self.causality = {v.name: v.causality for v in md.modelVariables}
        cls = FMU3Slave if md.fmiVersion == "3.0" else FMU2Slave
        self.v3 = md.fmiVersion == "3.0"
        self.fmu = cls(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier,
                       instanceName=f"{md.coSimulation.modelIdentifier}-{tag}")
        self.fmu.instantiate()
        if not self.v3:
            self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode() if not self.v3 else self.fmu.enterInitializationMode(startTime=0.0)

    def set(self, name, value):
        vr, ty = [self.vr[name]], self.types[name]
        if ty in ("Real", "Float64"):
            (self.fmu.setFloat64 if self.v3 else self.fmu.setReal)(vr, [float(value)])
        else:
            (self.fmu.setInt32 if self.v3 else self.fmu.setInteger)(vr, [int(value)])

    def get(self, names):
        vrs = [self.vr[n] for n in names]
        return (self.fmu.getFloat64 if self.v3 else self.fmu.getReal)(vrs)

    def step(self, t, h):
        self.fmu.doStep(t, h)

    def outputs(self):
        """The names of every Real (Float64) output."""
        return [n for n, c in self.causality.items() if c == "output" and self.types[n] in ("Real", "Float64")]

    def get_state(self):
        return self.fmu.getFMUState() if self.v3 else self.fmu.getFMUstate()

    def set_state(self, s):
        (self.fmu.setFMUState if self.v3 else self.fmu.setFMUstate)(s)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
