"""Checks of an FMU's interface contract (docs/interface.md), shared by the
tests of ShakingTable.fmu and DobController.fmu."""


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
