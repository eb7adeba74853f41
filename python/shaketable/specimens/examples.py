"""OpenSees specimens to copy: build functions and the specimens they make.

    python -m shaketable.specimens.examples linear|bouc-wen|two-storey|fibre-column

runs one on the closed-loop table (ShakingTable.fmu with specimen_model =
external, DobController.fmu, the built-in test signal) and prints what it did.

Each `*_model(ops, ...)` builds a model with OpenSeesPy (`ops`); each
`*_specimen(...)` wraps it in an `OpenSees` specimen. The SDOF and shear-frame
models are the storeys of Specimen.fmu: floor i of mass m_i on a storey of
stiffness k_i and damping c_i (a zeroLength element: Elastic, or BoucWen, in
parallel with Viscous), in a 1-D model whose node 0 is the table.

Our Bouc-Wen storey (Specimen.fmu, ShakingTable.fmu):
    V = alpha k d + (1 - alpha) k u_y z + c d',
    u_y z' = d' - beta |d'| |z|^(n-1) z - gamma d' |z|^n
is OpenSees's `uniaxialMaterial BoucWen alpha ko n gamma_O beta_O Ao deltaA
deltaNu deltaEta` (force alpha ko d + (1 - alpha) ko z_O) with
    z_O = u_y z, ko = k, Ao = 1, beta_O = beta / u_y^n, gamma_O = gamma / u_y^n,
    deltaA = deltaNu = deltaEta = 0 (no degradation).
"""

import argparse
import math
import sys

from .opensees import OpenSees

# Specimen.fmu's defaults: the 6.6 Hz storey of Table 1 and its Bouc-Wen shape.
M, K, C = 590.0, 1.00e6, 48.71
BOUC_WEN = {"yield_drift": 2e-3, "alpha": 0.1, "beta": 0.5, "gamma": 0.5, "n": 1.0}


def bouc_wen_opensees(k, yield_drift, alpha, beta, gamma, n):
    """Our Bouc-Wen parameters -> the arguments of OpenSees's BoucWen material
    after its tag: (alpha, ko, n, gamma_O, beta_O, Ao, deltaA, deltaNu, deltaEta)."""
    s = yield_drift ** n
    return (alpha, k, n, gamma / s, beta / s, 1.0, 0.0, 0.0, 0.0)


def _storey(ops, i, k, c, bouc_wen=None):
    """Storey i (1-based) between nodes i-1 and i: spring (+ Bouc-Wen) in parallel with c."""
    spring, damper, both = 10 * i + 1, 10 * i + 2, 10 * i + 3
    if bouc_wen is None:
        ops.uniaxialMaterial("Elastic", spring, k)
    else:
        ops.uniaxialMaterial("BoucWen", spring, *bouc_wen_opensees(k, **bouc_wen))
    ops.uniaxialMaterial("Viscous", damper, c, 1.0)
    ops.uniaxialMaterial("Parallel", both, spring, damper)
    ops.element("zeroLength", i, i - 1, i, "-mat", both, "-dir", 1)


def shear_frame_model(ops, masses, stiffnesses, dampings, bouc_wen=None):
    """N storeys in a 1-D model: node 0 the table (fixed: the base), node i floor i."""
    if not (len(masses) == len(stiffnesses) == len(dampings) >= 1):
        raise ValueError(f"shear_frame_model: {len(masses)} masses, {len(stiffnesses)} stiffnesses and "
                         f"{len(dampings)} dampings: one of each per storey")
    ops.model("basic", "-ndm", 1, "-ndf", 1)
    ops.node(0, 0.0)
    ops.fix(0, 1)
    for i, (m, k, c) in enumerate(zip(masses, stiffnesses, dampings), start=1):
        ops.node(i, 0.0)
        ops.mass(i, m)
        _storey(ops, i, k, c, bouc_wen)


def sdof_model(ops, mass=M, stiffness=K, damping=C, bouc_wen=None):
    """One storey: the SDOF (linear, or Bouc-Wen with bouc_wen = dict of BOUC_WEN's keys)."""
    shear_frame_model(ops, [mass], [stiffness], [damping], bouc_wen)


def linear_sdof_specimen(mass=M, stiffness=K, damping=C, substeps=1):
    """The linear SDOF (Newmark average acceleration: exact energy, no yielding to iterate)."""
    return OpenSees(sdof_model, 0, 1, build_args={"mass": mass, "stiffness": stiffness, "damping": damping},
                    algorithm=("Linear",), substeps=substeps, record={"floor_displacement_1": (1, 1)},
                    name="linear_sdof")


def bouc_wen_sdof_specimen(mass=M, stiffness=K, damping=C, substeps=1, **bouc_wen):
    """The Bouc-Wen SDOF; bouc_wen overrides BOUC_WEN's yield_drift, alpha, beta, gamma, n."""
    unknown = set(bouc_wen) - set(BOUC_WEN)
    if unknown:
        raise ValueError(f"bouc_wen_sdof_specimen: unknown Bouc-Wen parameters {sorted(unknown)} "
                         f"(known: {sorted(BOUC_WEN)})")
    bw = {**BOUC_WEN, **bouc_wen}
    return OpenSees(sdof_model, 0, 1, substeps=substeps, record={"floor_displacement_1": (1, 1)},
                    build_args={"mass": mass, "stiffness": stiffness, "damping": damping, "bouc_wen": bw},
                    name="bouc_wen_sdof")


TWO_STOREY = {"masses": [590.0, 590.0], "stiffnesses": [1.00e6, 1.00e6], "dampings": [48.71, 48.71]}


def two_storey_specimen(masses=None, stiffnesses=None, dampings=None, substeps=1):
    """A two-storey shear frame (default: two 6.6 Hz storeys of Table 1 stacked)."""
    args = {"masses": list(masses or TWO_STOREY["masses"]),
            "stiffnesses": list(stiffnesses or TWO_STOREY["stiffnesses"]),
            "dampings": list(dampings or TWO_STOREY["dampings"])}
    return OpenSees(shear_frame_model, 0, 1, build_args=args, algorithm=("Linear",), substeps=substeps,
                    record={"floor_displacement_1": (1, 1), "floor_displacement_2": (2, 1)},
                    name="two_storey")


# A reinforced-concrete cantilever column: 0.25 m square, 1.5 m tall, 4 bars of
# 16 mm (fy = 420 MPa), f'c = 30 MPa, carrying 1200 kg on top (axial load 11.8 kN).
COLUMN = {"height": 1.5, "width": 0.25, "cover": 0.03, "bar_area": 2.01e-4, "fc": 30e6, "fy": 420e6,
          "top_mass": 1200.0, "damping_ratio": 0.02}


def fibre_column_model(ops, height, width, cover, bar_area, fc, fy, top_mass, damping_ratio, g=9.81):
    """2-D cantilever: node 1 on the table (fixed), node 2 on top carrying top_mass;
    a forceBeamColumn with 5 Gauss-Lobatto points of a fibre section (unconfined
    Concrete01 cover and core, Steel02 bars), P-Delta, gravity applied first,
    stiffness-proportional damping at damping_ratio of the first mode."""
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    ops.node(1, 0.0, 0.0)
    ops.node(2, 0.0, height)
    ops.fix(1, 1, 1, 1)
    ops.mass(2, top_mass, top_mass, 0.0)
    ec, es = 4700e6 * math.sqrt(fc / 1e6), 200e9  # ACI 318 modulus of the concrete, steel [Pa]
    eps_c0 = 2.0 * fc / ec
    ops.uniaxialMaterial("Concrete01", 1, -fc, -eps_c0, -0.2 * fc, -0.0035)
    ops.uniaxialMaterial("Steel02", 2, fy, es, 0.01, 18.0, 0.925, 0.15)
    y = width / 2.0
    yb = y - cover
    ops.section("Fiber", 1)
    ops.patch("rect", 1, 10, 1, -y, -y, y, y)
    ops.layer("straight", 2, 2, bar_area, -yb, yb, -yb, -yb)
    ops.layer("straight", 2, 2, bar_area, yb, yb, yb, -yb)
    ops.geomTransf("PDelta", 1)
    ops.beamIntegration("Lobatto", 1, 1, 5)
    ops.element("forceBeamColumn", 1, 1, 2, 1, 1)
    # Gravity, then held constant (time back to 0 for the table's run).
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(2, 0.0, -top_mass * g, 0.0)
    ops.constraints("Plain")
    ops.numberer("RCM")
    ops.system("BandGeneral")
    ops.test("NormDispIncr", 1e-12, 50)
    ops.algorithm("Newton")
    ops.integrator("LoadControl", 0.1)
    ops.analysis("Static")
    if ops.analyze(10) != 0:
        raise RuntimeError("fibre_column_model: the gravity analysis did not converge")
    ops.loadConst("-time", 0.0)
    ops.wipeAnalysis()
    # Uncracked lateral stiffness 3 E I / L^3 sets the damping's frequency.
    omega = math.sqrt(3.0 * ec * width ** 4 / 12.0 / height ** 3 / top_mass)
    ops.rayleigh(0.0, 0.0, 2.0 * damping_ratio / omega, 0.0)


def fibre_column_specimen(substeps=2, **column):
    """The RC column (COLUMN's parameters, overridable) as a specimen."""
    unknown = set(column) - set(COLUMN)
    if unknown:
        raise ValueError(f"fibre_column_specimen: unknown parameters {sorted(unknown)} (known: {sorted(COLUMN)})")
    return OpenSees(fibre_column_model, 1, 1, build_args={**COLUMN, **column}, substeps=substeps,
                    test=("NormDispIncr", 1e-10, 50), record={"top_drift": (2, 1)}, name="fibre_column")


EXAMPLES = {"linear": linear_sdof_specimen, "bouc-wen": bouc_wen_sdof_specimen, "two-storey": two_storey_specimen,
            "fibre-column": fibre_column_specimen}


def main(argv=None):
    import numpy as np

    from .. import cosim
    from ..presets import PRESETS
    from ..sweep import default_fmu

    p = argparse.ArgumentParser(prog="python -m shaketable.specimens.examples",
                                description="Run an OpenSees example specimen on the closed-loop table "
                                            "(ShakingTable.fmu external + DobController.fmu, Gauss-Seidel).")
    p.add_argument("example", choices=sorted(EXAMPLES))
    p.add_argument("--duration", type=float, default=4.0, help="built-in signal duration [s] (1 s ramps)")
    p.add_argument("--dob", choices=("on", "off"), default="on")
    p.add_argument("--preset", choices=sorted(PRESETS), default="tuned")
    p.add_argument("--substeps", type=int, default=None, help="OpenSees steps per 0.2 ms step")
    a = p.parse_args(argv)
    if not a.duration > 0:
        p.error(f"--duration {a.duration}: must be positive")
    if a.substeps is not None and a.substeps < 1:
        p.error(f"--substeps {a.substeps}: must be at least 1")
    kw = {} if a.substeps is None else {"substeps": a.substeps}
    spec = EXAMPLES[a.example](**kw)
    ctrl = {**PRESETS[a.preset], "dob_enabled": a.dob == "on", "reference_source": "builtin",
            "reference_duration": a.duration, "reference_ramp": min(1.0, a.duration / 4)}
    n = int(round(a.duration / cosim.H))
    out = cosim.run_closed_loop(default_fmu("ShakingTable"), default_fmu("DobController"),
                                {"specimen_model": "external"}, ctrl, n, specimen=spec)
    acc, d = out["table_acceleration"], out["base_force"]
    print(f"{spec!r}: {n} steps of {cosim.H * 1e3:g} ms, {1e6 * out['wall_s'] / n:.1f} us per step")
    print(f"  table acceleration RMS {np.sqrt(np.mean(acc ** 2)):.4g} m/s2, peak {np.max(np.abs(acc)):.4g} m/s2")
    print(f"  base force peak {np.max(np.abs(d)):.4g} N")
    for name in spec.output_names[1:]:
        print(f"  {name} peak {np.max(np.abs(out[name])) * 1e3:.4g} mm (relative to the table)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
