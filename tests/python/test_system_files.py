"""The system files scripts/build-fmus writes from systems/wmr_closed_loop.toml, opened by real
tools: the SSP against the SSP 1.0 schema (fmpy ships it), libcosim on the SSP and on the OSP
system structure, and fmpy's simulate_ssp with each parameter set."""
import io
import os
import zipfile

import numpy as np
import pytest
from lxml import etree

from conftest import FMU_DIR
from wmrharness.system import System
from wmrharness.studies.tools import libcosim

SSP = os.path.join(FMU_DIR, "wmr_closed_loop.ssp")
OSP = os.path.join(FMU_DIR, "osp")
PAPER_E_BOUND = 2.402e-2


@pytest.fixture(scope="module", autouse=True)
def built():
    for p in (SSP, os.path.join(OSP, "OspSystemStructure.xml")):
        if not os.path.exists(p):
            pytest.fail(f"{p} is missing: scripts/build-fmus writes it")


def _schema(name):
    import fmpy.ssp

    return etree.XMLSchema(file=os.path.join(os.path.dirname(fmpy.ssp.__file__), "schema", name))


def test_the_ssp_is_valid_against_the_ssp_1_0_schema_and_a_broken_copy_is_not():
    z = zipfile.ZipFile(SSP)
    ssd = etree.fromstring(z.read("SystemStructure.ssd"))
    schema = _schema("SystemStructureDescription.xsd")
    assert schema.validate(ssd), schema.error_log
    ssv = _schema("SystemStructureParameterValues.xsd")
    sets = [n for n in z.namelist() if n.endswith(".ssv")]
    assert sorted(sets) == sorted(f"resources/{s}.ssv" for s in System.load().parameter_sets)
    for n in sets:
        assert ssv.validate(etree.fromstring(z.read(n))), (n, ssv.error_log)
    # Broken: a connection without its end connector, and a connector of an unknown kind.
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription"}
    broken = etree.fromstring(z.read("SystemStructure.ssd"))
    del broken.find(".//ssd:Connection", ns).attrib["endConnector"]
    assert not schema.validate(broken)
    broken = etree.fromstring(z.read("SystemStructure.ssd"))
    broken.find(".//ssd:Connector", ns).attrib["kind"] = "sideways"
    assert not schema.validate(broken)


def test_the_ssp_holds_the_description_of_the_loop():
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(SSP)  # fmpy validates it again on reading
    system = System.load()
    assert [e.name for e in ssd.system.elements] == [c.name for c in system.components]
    got = {(c.startElement + "." + c.startConnector, c.endElement + "." + c.endConnector) for c in ssd.system.connections}
    assert got == set(system.connections)


def test_libcosim_runs_the_shipped_ssp_as_it_is_and_meets_section_v():
    # libcosim's fixed-step algorithm steps every FMU, then exchanges (Jacobi); with nothing
    # changed the loop gives section V's result (measured 0.019356 / 1.894e-3, as wmr-cosim in
    # any scheme).
    e, eth = libcosim(FMU_DIR, "ssp")
    assert e < PAPER_E_BOUND and abs(e / 0.0194 - 1) < 0.1 and eth < 2e-3, (e, eth)
    # Direct feedthrough in a Jacobi master feeds the plant voltages one exchange old (0.042).
    e1, _ = libcosim(FMU_DIR, "ssp", output_timing=1)
    assert e1 > e, (e1, e)


def test_libcosim_runs_the_osp_system_structure():
    e, eth = libcosim(FMU_DIR, "osp")
    assert e < PAPER_E_BOUND and eth < 2e-3, (e, eth)


@pytest.mark.parametrize("name", list(System.load().parameter_sets))
def test_fmpy_simulate_ssp_runs_each_parameter_set(name):
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssv

    # fmpy applies only a parameter set handed to it, read from the archive's SSV.
    with zipfile.ZipFile(SSP) as z:
        path = os.path.join(os.path.dirname(SSP), f".{name}.ssv")
        with open(path, "wb") as f:
            f.write(z.read(f"resources/{name}.ssv"))
    try:
        parameters = read_ssv(path)
    finally:
        os.remove(path)
    res = simulate_ssp(SSP, stop_time=2.0, step_size=1e-3, parameter_set=parameters)
    assert len(res) >= 2000 and res["time"][-1] > 1.99
    for col in res.dtype.names:
        assert np.all(np.isfinite(res[col].astype(float))), col
