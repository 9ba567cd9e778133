"""Native FMUs: the models in C over one version-neutral core (Co-Simulation and Model Exchange).

Layout (docs/native.md):

* ``core/model.h``: the model API a model file implements, in the core's own types;
  ``core/instance.h`` / ``core/instance.c``: every rule of an FMU, once (state machine, argument and
  range checks, logging, FMU state, CS step checks, ME), as functions the FMI adapters call;
* ``fmi2/fmi2.c`` and ``fmi3/fmi3.c``: the FMI 2.0 and FMI 3.0 adapters, each every function of its
  standard over the core;
* ``models/<stem>.h`` / ``models/<stem>.c``: one model each (its ModelData and equations);
* ``common/``: C shared by several models (deterministic math, the road generator).

This package holds the C sources and where they are; :mod:`fmu_mount.build.native` and
:mod:`fmu_mount.build.fmi3` generate ``config.h`` and ``modelDescription.xml`` from the variable
table (:mod:`fmu_mount.fmus.variables`), compile, pack and validate the FMUs.
"""
from pathlib import Path

HERE = Path(__file__).resolve().parent
CORE_DIR = HERE / "core"
CORE_FILES = ("model.h", "instance.h", "instance.c")
# FMI version -> (the folder of its adapter, the adapter's C file, the standard's headers, copies of fmpy's)
ADAPTERS = {2: (HERE / "fmi2", "fmi2.c", ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")),
            3: (HERE / "fmi3", "fmi3.c", ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h"))}
MODELS_DIR = HERE / "models"
# model name -> stem of its files in models/
MODEL_FILES = {"HydraulicMount": "hydraulic_mount", "QuarterCar": "quarter_car", "RoadProfile": "road_profile",
               "Powertrain": "powertrain"}
COMMON_DIR = HERE / "common"
# model name -> the shared C files of common/ it compiles with (.c) and includes (.h)
MODEL_COMMON = {"RoadProfile": ("detmath.h", "detmath.c", "pcg64.h", "pcg64.c", "road.h", "road.c")}

__all__ = ["HERE", "CORE_DIR", "CORE_FILES", "ADAPTERS", "MODELS_DIR", "MODEL_FILES", "COMMON_DIR", "MODEL_COMMON",
           "needs_completed_integrator_step"]


def needs_completed_integrator_step(model: str) -> bool:
    """True if the model's header defines MODEL_HAS_COMPLETED_STEP (it follows its run at Model Exchange's
    completed integrator steps, core/model.h): its model description then asks the host for them."""
    stem = MODEL_FILES.get(model)
    return stem is not None and "#define MODEL_HAS_COMPLETED_STEP" in (MODELS_DIR / f"{stem}.h").read_text()
