"""Runs pytest inside Blender on the test files given after '--'.

    BLENDER_USER_SCRIPTS=<clone>/addon blender -b --factory-startup --python-exit-code 1 \\
        --addons sdf_displace --python tests/blender/run_in_blender.py -- tests/blender/test_engine.py

Blender 3.4 on Debian runs the system Python 3.11, so its pytest and numpy import here.
A failing test raises at the end, so --python-exit-code 1 makes Blender exit with 1.
"""
import os
import sys

import pytest

args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
here = os.path.dirname(os.path.abspath(__file__))
code = pytest.main(["-q", "-p", "no:cacheprovider", "--rootdir", here] + args)
if code != 0:
    raise SystemExit("pytest inside Blender failed with exit code %d" % int(code))
