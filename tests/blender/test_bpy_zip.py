"""The installable zip (addon/make_zip.py) installs and renders in a Blender with no clone on
its paths, as a user installs it: an extension in Blender 4.2+ (validated by Blender's own
extension tool, installed with Install from Disk), a legacy add-on in Blender 3.4."""
import os
import subprocess
import sys
import textwrap
import zipfile

import bpy
import pytest
from conftest import CLONE, blender_command

sys.path.insert(0, os.path.join(CLONE, "addon"))
import make_zip  # noqa: E402

EXTENSIONS = bpy.app.version >= (4, 2, 0)

# What the child Blender runs: install, enable, render, and say where the module came from.
INSTALL_EXTENSION = """
    bpy.ops.extensions.package_install_files(filepath=%(zip)r, repo="user_default", enable_on_install=True)
    import bl_ext.user_default.sdf_displace.engine as engine
"""
INSTALL_LEGACY = """
    bpy.ops.preferences.addon_install(filepath=%(zip)r)
    bpy.ops.preferences.addon_enable(module="sdf_displace")
    import sdf_displace.engine as engine
"""
RENDER = """
    sc = bpy.context.scene
    sc.render.engine = "SDF_DISPLACE"
    sc.render.resolution_x, sc.render.resolution_y = 32, 24
    sc.sdf_displace.samples = 1
    bpy.ops.render.render()
    assert engine.LAST_RENDER is not None
    mod = engine.native().__file__
    assert "/lib/sdfdisplace/" in mod and mod.startswith(%(user)r), mod
    print("ZIP OK", mod)
"""


def _blender_ext():
    """Blender's own extension command line tool (bl_pkg/cli/blender_ext.py) of this Blender."""
    for base in bpy.utils.script_paths():
        path = os.path.join(base, "addons_core", "bl_pkg", "cli", "blender_ext.py")
        if os.path.isfile(path):
            return path
    pytest.fail("Blender %s has no bl_pkg/cli/blender_ext.py" % bpy.app.version_string)


def test_zip_holds_a_valid_extension_manifest(tmp_path):
    module_dir = os.environ.get("SDF_DISPLACE_MODULE_DIR")
    if not module_dir:
        pytest.skip("SDF_DISPLACE_MODULE_DIR (the build tree's python/ folder) is not set")
    zip_path = make_zip.make_zip(os.path.join(module_dir, "sdfdisplace"), str(tmp_path / "sdf_displace.zip"))
    with zipfile.ZipFile(zip_path) as z:
        names = set(z.namelist())
    assert {"sdf_displace/__init__.py", "sdf_displace/blender_manifest.toml"} <= names
    assert any(n.startswith("sdf_displace/lib/sdfdisplace/_native") for n in names)
    if not EXTENSIONS:
        pytest.skip("Blender %s predates extensions" % bpy.app.version_string)
    proc = subprocess.run([sys.executable, _blender_ext(), "validate", zip_path], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0 and "Success" in proc.stdout, proc.stdout + proc.stderr


def test_zip_installs_and_renders(tmp_path):
    module_dir = os.environ.get("SDF_DISPLACE_MODULE_DIR")
    if not module_dir:
        pytest.skip("SDF_DISPLACE_MODULE_DIR (the build tree's python/ folder) is not set")
    zip_path = make_zip.make_zip(os.path.join(module_dir, "sdfdisplace"), str(tmp_path / "sdf_displace.zip"))
    script = tmp_path / "install.py"
    body = (INSTALL_EXTENSION if EXTENSIONS else INSTALL_LEGACY) + RENDER
    script.write_text("import bpy\n" + textwrap.dedent(body % {"zip": zip_path, "user": str(tmp_path)}))
    env = {k: v for k, v in os.environ.items() if k not in ("SDF_DISPLACE_MODULE_DIR", "PYTHONPATH")}
    env["BLENDER_USER_SCRIPTS"] = str(tmp_path / "scripts")
    env["BLENDER_USER_CONFIG"] = str(tmp_path / "config")
    env["BLENDER_USER_EXTENSIONS"] = str(tmp_path / "extensions")
    proc = subprocess.run(blender_command(str(script)), env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and "ZIP OK" in proc.stdout, proc.stdout[-2000:] + proc.stderr[-2000:]
