"""A do-nothing pythonfmu slave: the interface of a real FMU, no equations.

benchmarks/bench.py copies this script under a unique file stem and class name
(pythonfmu imports a slave by its file stem and names the model after the
class), and builds it with ``resources/null_interface.json``: the real FMU's
inputs, outputs and parameters (name, type, causality, variability, start)
read from its model description.  Every variable is stored in a dict; setters
store, getters return what was stored (outputs 0), ``do_step`` does nothing.
So a step through fmpy costs only the FMI/pythonfmu/fmpy plumbing of the same
interface: the denominator of the benchmark's ratios.

One class deriving from Fmi2Slave (pythonfmu 0.7.0 takes the script's deepest
Fmi2Slave subclass: fmu_mount/fmus/slave_support.py says what it requires).
"""
import json
import os

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String

INTERFACE_FILE = "null_interface.json"
TYPES = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
ZERO = {"Real": 0.0, "Integer": 0, "Boolean": False, "String": ""}


class NullSlave(Fmi2Slave):
    author = "fmu-mount benchmarks"
    description = "do-nothing slave with the interface of a real FMU (benchmark baseline)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        with open(os.path.join(self.resources, INTERFACE_FILE)) as fh:
            interface = json.load(fh)
        self._values = {}
        for var in interface:
            name, kind = var["name"], var["type"]
            start = var.get("start")
            self._values[name] = ZERO[kind] if start is None else start
            args = dict(causality=getattr(Fmi2Causality, var["causality"]),
                        variability=getattr(Fmi2Variability, var["variability"]),
                        getter=lambda n=name: self._values[n])
            if var["causality"] != "output":
                args["setter"] = lambda value, n=name: self._values.__setitem__(n, value)
                args["start"] = self._values[name]
            self.register_variable(TYPES[kind](name, **args), nested=False)

    def do_step(self, current_time, step_size):
        return True
