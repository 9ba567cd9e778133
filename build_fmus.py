#!/usr/bin/env python
"""Build the fmu-mount FMUs: ``python build_fmus.py [--out DIR] [--design C4 ...] [--docs FILE]``.

A thin command line over :func:`fmu_mount.build.build_all` (see that module
for what is built, completed and validated).  Exit status 1 and the list of
problems if an FMU does not validate.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fmu_mount.build import main  # noqa: E402

if __name__ == "__main__":
    code = main()
    # The reference runs load the FMUs into this process; pythonfmu 0.7.0 frees memory twice when
    # its library is unloaded at interpreter exit (docs/hosts.md), which can abort the process
    # after a successful build.  Everything is written and flushed: leave without finalisation.
    sys.stdout.flush()
    sys.stderr.flush()
    import os

    os._exit(code)
