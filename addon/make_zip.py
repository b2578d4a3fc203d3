"""Builds the installable add-on zip: addon/sdf_displace plus the built module inside it.

    python3 addon/make_zip.py --module-dir <build>/python/sdfdisplace --out <build>/sdf_displace_addon.zip

The zip holds sdf_displace/ (the add-on) with the native package at sdf_displace/lib/sdfdisplace/,
where the add-on looks for it (helpers/locate.py). Install it with Blender's Edit > Preferences >
Add-ons > Install..., then enable "Render: SDF Displace". The module is built for Python 3.11, the
interpreter of Debian's Blender 3.4.
"""
import argparse
import os
import sys
import zipfile

ADDON = os.path.join(os.path.dirname(os.path.abspath(__file__)), "sdf_displace")
SKIP_DIRS = {"__pycache__", "lib"}


def _files(root, prefix):
    for d, dirs, files in os.walk(root):
        dirs[:] = sorted(x for x in dirs if x not in SKIP_DIRS)
        for f in sorted(files):
            if f.endswith((".pyc", ".pyo")):
                continue
            path = os.path.join(d, f)
            yield path, os.path.join(prefix, os.path.relpath(path, root))


def make_zip(module_dir, out):
    if not os.path.isfile(os.path.join(module_dir, "__init__.py")):
        raise SystemExit("make_zip.py: %s is not the built sdfdisplace package (no __init__.py)" % module_dir)
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for path, name in _files(ADDON, "sdf_displace"):
            z.write(path, name)
        for path, name in _files(module_dir, os.path.join("sdf_displace", "lib", "sdfdisplace")):
            z.write(path, name)
    return out


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--module-dir", required=True, help="the built package, <build>/python/sdfdisplace")
    p.add_argument("--out", required=True, help="the zip to write")
    a = p.parse_args(argv)
    print(make_zip(a.module_dir, a.out))


if __name__ == "__main__":
    sys.exit(main())
