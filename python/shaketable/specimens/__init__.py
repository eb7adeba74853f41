"""Specimens written in Python, to stand on ShakingTable.fmu where Specimen.fmu stands.

A Python specimen has the interface of Specimen.fmu, as methods:

    initialize(start_time, stop_time)   build the model (once, before the first step)
    set_motion(displacement, velocity)  the table's displacement [m] and velocity [m/s] at t_n
    set_acceleration(acceleration)      the table's acceleration [m/s^2] at t_n
    base_force() -> float               D [N] at t_n: force of the specimen on the table,
                                        positive opposing the table's motion
    step(t, h)                          advance from t_n = t to t + h, the table's
                                        acceleration held at its value at t_n
    outputs() -> tuple                  values of `output_names` at t_n (base_force first)
    free()                              release the model

`shaketable.cosim.run_closed_loop(..., specimen=obj)` calls them in the order in
which it calls Specimen.fmu's fmi2SetReal / fmi2GetReal / fmi2DoStep.

Modules
-------
opensees  `OpenSees`: a model built by your OpenSeesPy function, driven by the table
examples  copyable OpenSees specimens: SDOF (linear, Bouc-Wen), two-storey shear
          frame, fibre-section column; `python -m shaketable.specimens.examples`
"""

from .opensees import OpenSees, OpenSeesError, import_opensees  # noqa: F401
