"""Checks of an FMU's interface contract (docs/interface.md) and of its
modelDescription.xml, shared by the tests of the FMUs."""

import pathlib
import zipfile


def check_interface(md, model_identifier, expect, parameters):
    """Asserts the FMI version and model identifier, each `expect`ed variable's
    (causality, unit), that each of `parameters` is a parameter, and that every
    variable carries a description. Returns the variables by name."""
    assert md.fmiVersion == "2.0" and md.coSimulation.modelIdentifier == model_identifier
    v = {x.name: x for x in md.modelVariables}
    for name, (causality, unit) in expect.items():
        assert name in v, name
        assert (v[name].causality, v[name].unit) == (causality, unit), name
    for name in parameters:
        assert v[name].causality == "parameter", name
    assert all(x.description for x in md.modelVariables), "every variable carries a description"
    return v


def enum_items(md, variable):
    """{item name: value} of the enumeration type of `variable`."""
    return {i.name: int(i.value) for t in md.typeDefinitions if t.name == variable.declaredType.name for i in t.items}


def assert_valid_against_xsd(fmu, version):
    """The archive's modelDescription.xml validates against the official FMI
    `version` (2 or 3) schema that fmpy ships."""
    import fmpy
    from lxml import etree

    schema_dir = pathlib.Path(fmpy.__file__).parent / "schema" / f"fmi{version}"
    xsd = schema_dir / f"fmi{version}ModelDescription.xsd"
    assert xsd.is_file(), f"fmpy no longer ships the FMI {version}.0 schema at {schema_dir}"
    schema = etree.XMLSchema(etree.parse(str(xsd)))
    with zipfile.ZipFile(fmu) as z:
        xml = etree.fromstring(z.read("modelDescription.xml"))
    ok = schema.validate(xml)
    assert ok, f"{pathlib.Path(fmu).name}: " + "\n".join(f"line {e.line}: {e.message}" for e in schema.error_log)
