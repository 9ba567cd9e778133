"""Co-simulation on fmpy: a fixed-step master, FMU instances, the monolithic reference, SSP export."""
from .master import Component, Connection, CoSimulation, CosimError, FmuInstance

__all__ = ["Component", "Connection", "CoSimulation", "CosimError", "FmuInstance"]
