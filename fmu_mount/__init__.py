"""fmu-mount: a multi-inertia-channel hydraulic engine mount as FMI 2.0 co-simulation FMUs.

Layers (imports point downward only):

* :mod:`fmu_mount.physics`: parameters, models, analytic references (numpy
  only at run time; a copy ships inside every FMU);
* :mod:`fmu_mount.fmus`: one pythonfmu slave per file;
* orchestration, validation, reports and the command line on top.
"""
__version__ = "0.1.0"
