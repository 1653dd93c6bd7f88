"""Every '#' a log message quotes is escaped, in both FMI versions: '#' is the escape character
of log messages (`#<valueReference>#` names a variable, '##' is a literal '#': FMI 2.0 section
2.1.5, FMI 3.0 section 2.3.1), so a '#' in what the importer or a file supplied (the instance
name, the resource location, a file's name or a bad line of it, a String parameter) must reach
the callback as '##'. Each case runs through the built FMU with fmpy and a raw resource
location as a hostile importer would pass it."""
import ctypes
import os
import pathlib
import re
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CoSimulation
from fmpy.fmi3 import FMU3Slave

from conftest import FMU_DIR
from wmrharness import master


def _unescaped(message):
    """What is left of `message` once every '##' and '#<digits>#' is taken out, left to right,
    as a tool reads it: it holds a '#' only where one stands unescaped."""
    return re.sub(r"##|#[0-9]+#", "", message)


class Logged:
    """An instance of FMU `name` (FMI `version`) unzipped into `folder`, with its resource
    location passed raw (FMI 2.0: a file URI with the folder's characters as they are; FMI 3.0:
    the native path), logging on, every message kept."""

    def __init__(self, name, version, folder, instance_name):
        path = os.path.join(FMU_DIR, *(["fmi3"] if version == 3 else []), f"{name}.fmu")
        zipfile.ZipFile(path).extractall(folder)
        self.md = read_model_description(path)
        self.vr = {v.name: v for v in self.md.modelVariables}
        self.version = version
        self.messages = []
        if version == 3:
            self.fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=folder, modelIdentifier=name,
                                 instanceName=instance_name)
            # fmpy passes the resources folder's native path, '#' and all.
            self.fmu.instantiate(loggingOn=True, logMessage=self._log3)
        else:
            self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=folder, modelIdentifier=name,
                                 instanceName=instance_name)
            self.fmu.callbacks = master._callbacks(instance_name, self.messages)
            uri = "file://" + str(pathlib.Path(folder, "resources"))
            self.fmu.component = self.fmu.fmi2Instantiate(
                instance_name.encode(), fmi2CoSimulation, self.md.guid.encode(), uri.encode(),
                ctypes.byref(self.fmu.callbacks), False, True)
            assert self.fmu.component, self.messages
            self.fmu.setupExperiment(startTime=0.0)

    def _log3(self, env, status, category, message):
        self.messages.append((status, message.decode()))

    def set(self, name, value):
        var = self.vr[name]
        # fmpy names the types as each version does (Integer / Int32, Real / Float64), and so
        # do its setters.
        getattr(self.fmu, "set" + var.type)([var.valueReference], [value])

    def initialise(self):
        """Enter and exit initialisation mode; False if the exit was refused."""
        if self.version == 3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.enterInitializationMode()
        try:
            self.fmu.exitInitializationMode()
            return True
        except Exception:
            return False

    def close(self):
        self.fmu.freeInstance()

    def check(self, *escaped):
        """Every message obeys the rule, and together they quote each of `escaped`."""
        texts = [m for _, m in self.messages]
        assert texts, "the FMU logged nothing"
        for m in texts:
            assert "#" not in _unescaped(m), f"an unescaped '#' in {m!r}"
        for e in escaped:
            assert any(e in m for m in texts), (e, texts)


@pytest.fixture(params=[2, 3], ids=["fmi2", "fmi3"])
def version(request):
    return request.param


def test_the_rule_of_the_check_itself():
    assert _unescaped("a ##b## #12# c") == "a b  c"
    assert "#" in _unescaped("res#dir")
    assert "#" in _unescaped("#x#")


def test_a_hash_in_the_instance_name(tmp_path, version):
    # The instance name reaches the FMI 2.0 callback as its own argument (not a message); a
    # refused call logs a message, which must still obey the rule.
    f = Logged("wmr_plant", version, str(tmp_path / "p"), f"plant#{version}#")
    try:
        f.initialise()
        with pytest.raises(Exception):
            f.fmu.doStep(0.0, -1.0)
        f.check()
    finally:
        f.close()


def test_a_hash_in_the_resource_location(tmp_path, version):
    folder = str(tmp_path / "res#dir#")
    f = Logged("wmr_reference", version, folder, f"reference-res-{version}")
    try:
        f.set("profile", 4)
        f.set("table", "nonexistent#/table.csv")
        assert not f.initialise()
        f.check("res##dir##", "nonexistent##/table.csv")
    finally:
        f.close()


@pytest.mark.parametrize("profile, parameter, header", [(4, "table", "t, v_r, omega_r"),
                                                        (5, "waypoints", "x, y")])
def test_a_hash_in_a_files_name_and_in_its_bad_line(tmp_path, version, profile, parameter, header):
    folder = tmp_path / f"{parameter}-{version}"
    f = Logged("wmr_reference", version, str(folder), f"reference-{parameter}-{version}")
    try:
        bad = "1, 0.5#x, 0" if profile == 4 else "1, 2#y"
        (folder / "resources" / "file#1.csv").write_text(f"{header}\n0, 0{', 0' if profile == 4 else ''}\n{bad}\n")
        f.set("profile", profile)
        f.set(parameter, "file#1.csv")
        assert not f.initialise()
        f.check("file##1.csv", bad.replace("#", "##"))
    finally:
        f.close()


def test_a_hash_in_a_string_parameter(tmp_path, version):
    f = Logged("wmr_reference", version, str(tmp_path / "s"), f"reference-string-{version}")
    try:
        f.set("profile", 4)
        f.set("table", "no#such#file.csv")
        assert not f.initialise()
        f.check('table = "no##such##file.csv"')
    finally:
        f.close()
