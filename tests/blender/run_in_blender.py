"""Runs pytest inside Blender on the test files given after '--'.

Blender itself (Debian's 3.4: the system Python 3.11, whose pytest and numpy import here):

    BLENDER_USER_SCRIPTS=<clone>/addon blender -b --factory-startup --python-exit-code 1 \\
        --addons sdf_displace --python tests/blender/run_in_blender.py -- tests/blender/test_bpy_engine.py

Blender as a Python module (the pinned `bpy` from PyPI in a virtual environment with pytest):

    BLENDER_USER_SCRIPTS=<clone>/addon <venv>/bin/python tests/blender/run_in_blender.py -- tests/blender/...

There the add-on is enabled here, as --addons does for the binary. A failing test raises at the
end, so Blender exits with 1 (--python-exit-code 1; the module's Python exits with 1 by itself).
"""
import os
import sys

import bpy  # noqa: F401  (first: as a module, bpy must be imported before addon_utils)
import addon_utils
import pytest

if not addon_utils.check("sdf_displace")[1]:
    addon_utils.enable("sdf_displace", default_set=True, handle_error=None)
args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
here = os.path.dirname(os.path.abspath(__file__))
code = pytest.main(["-q", "-p", "no:cacheprovider", "--rootdir", here] + args)
if code != 0:
    raise SystemExit("pytest inside Blender failed with exit code %d" % int(code))
