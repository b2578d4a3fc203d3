"""The module imports and renders inside Blender (blender -b --factory-startup --python-expr).
Skipped where there is no blender, or with SDF_SKIP_BLENDER=1 (ctest runs it as its own test)."""
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

import sdfdisplace as sd

HERE = pathlib.Path(__file__).resolve().parent


@pytest.mark.skipif(os.environ.get("SDF_SKIP_BLENDER") == "1", reason="SDF_SKIP_BLENDER=1")
@pytest.mark.skipif(shutil.which("blender") is None, reason="blender not installed")
def test_import_and_render_in_blender():
    build = pathlib.Path(sd.__file__).resolve().parent.parent  # the directory holding sdfdisplace/
    expr = (f"import sys, runpy; sys.path.insert(0, {str(build)!r}); import sdfdisplace; "
            f"runpy.run_path({str(HERE / 'blender_check.py')!r}, run_name='__main__')")
    cmd = ["blender", "-b", "--factory-startup", "--python-exit-code", "1", "--python-expr", expr]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    out = result.stdout + result.stderr
    assert result.returncode == 0, out
    assert "sdfdisplace " in out and "in Blender 3." in out, out
    print(out, file=sys.stderr)
