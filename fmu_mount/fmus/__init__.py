"""The FMU slaves: one pythonfmu ``Fmi2Slave`` per file, variables and stepping only.

Every script has a unique file stem and class name (pythonfmu imports the
script by its stem, and a shared stem or class makes one FMU silently run
another's code).  The slaves import nothing from ``fmu_mount``: at run time
they load the copy of :mod:`fmu_mount.physics` that ``fmu_mount.build``
ships in each FMU's ``resources/`` as the package :data:`PHYSICS_PACKAGE`,
and ``slave_support.py`` (:data:`SUPPORT_FILE`, the plumbing they share:
metadata helpers, bad-value messages, pythonfmu workarounds) from their own
folder.

A slave's variables are the rows of its model's table in ``variables.py``
(:data:`TABLE_FILE`), which the builder also reads for the inputs, the
outputs' dependencies and their dependencies in Initialization Mode.
"""
from pathlib import Path

__all__ = ["SLAVES", "PHYSICS_PACKAGE", "START_VALUES_FILE", "SUPPORT_FILE", "TABLE_FILE", "script_path", "MODELS"]

HERE = Path(__file__).resolve().parent

# model name (= class name = modelIdentifier) -> script stem
SLAVES = {
    "HydraulicMount": "hydraulic_mount_fmu",
    "QuarterCar": "quarter_car_fmu",
    "RoadProfile": "road_profile_fmu",
    "Powertrain": "powertrain_fmu",
}
MODELS = tuple(SLAVES)

# Name of the physics package inside resources/, and of the optional file of
# start-value overrides (design variants); slave_support.py repeats these names.
PHYSICS_PACKAGE = "fmu_mount_physics"
START_VALUES_FILE = "start_values.json"
# The plumbing the slaves share, shipped beside each script (each loads it from its own folder).
SUPPORT_FILE = HERE / "slave_support.py"
# The variable table of every model (variables.py), shipped beside slave_support.py, which loads it.
TABLE_FILE = HERE / "variables.py"


def script_path(model: str) -> Path:
    """The slave script of ``model`` (one of :data:`MODELS`)."""
    return HERE / f"{SLAVES[model]}.py"
