"""The installable zip (addon/make_zip.py) installs and renders in a Blender with no clone on
its paths: Preferences > Add-ons > Install, as a user does it."""
import os
import subprocess
import sys
import textwrap

import bpy
import pytest
from conftest import CLONE

sys.path.insert(0, os.path.join(CLONE, "addon"))
import make_zip  # noqa: E402


def test_zip_installs_and_renders(tmp_path):
    module_dir = os.environ.get("SDF_DISPLACE_MODULE_DIR")
    if not module_dir:
        pytest.skip("SDF_DISPLACE_MODULE_DIR (the build tree's python/ folder) is not set")
    zip_path = make_zip.make_zip(os.path.join(module_dir, "sdfdisplace"), str(tmp_path / "sdf_displace.zip"))
    script = tmp_path / "install.py"
    script.write_text(textwrap.dedent("""
        import bpy, sys
        bpy.ops.preferences.addon_install(filepath=%r)
        bpy.ops.preferences.addon_enable(module="sdf_displace")
        import sdf_displace.engine as engine
        sc = bpy.context.scene
        sc.render.engine = "SDF_DISPLACE"
        sc.render.resolution_x, sc.render.resolution_y = 32, 24
        sc.sdf_displace.samples = 1
        bpy.ops.render.render()
        assert engine.LAST_RENDER is not None
        mod = engine.native().__file__
        assert "/lib/sdfdisplace/" in mod and mod.startswith(%r), mod
        print("ZIP OK", mod)
    """ % (zip_path, str(tmp_path / "scripts"))))
    env = {k: v for k, v in os.environ.items() if k not in ("SDF_DISPLACE_MODULE_DIR", "PYTHONPATH")}
    env["BLENDER_USER_SCRIPTS"] = str(tmp_path / "scripts")
    env["BLENDER_USER_CONFIG"] = str(tmp_path / "config")
    proc = subprocess.run([bpy.app.binary_path, "-b", "--factory-startup", "--python-exit-code", "1",
                           "--python", str(script)], env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and "ZIP OK" in proc.stdout, proc.stdout[-2000:] + proc.stderr[-2000:]
