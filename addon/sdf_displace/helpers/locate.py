"""Where the add-on looks for the native `sdfdisplace` module, without bpy.

In order: an importable `sdfdisplace` (installed, or on PYTHONPATH); the directory
in $SDF_DISPLACE_MODULE_DIR; `lib/` inside the add-on (the installable zip puts
the module there); the clone's build trees, <clone>/build/python first, then any
other <clone>/build*/python, newest first. <clone> is two levels above the real
add-on directory (<clone>/addon/sdf_displace), symlinks resolved.
"""
import glob
import os

MODULE = "sdfdisplace"
ENV_DIR = "SDF_DISPLACE_MODULE_DIR"


def addon_dir():
    return os.path.dirname(os.path.dirname(os.path.realpath(__file__)))


def clone_root(addon_path=None):
    """The clone's root if the add-on runs from a clone (it has a CMakeLists.txt), else None."""
    root = os.path.dirname(os.path.dirname(addon_path or addon_dir()))
    return root if os.path.isfile(os.path.join(root, "CMakeLists.txt")) else None


def _has_module(d):
    return os.path.isdir(os.path.join(d, MODULE)) or bool(glob.glob(os.path.join(d, MODULE + "*.so")))


def candidate_dirs(addon_path=None, environ=None):
    """Directories that hold an `sdfdisplace` package, in search order."""
    environ = os.environ if environ is None else environ
    addon_path = addon_path or addon_dir()
    dirs = []
    if environ.get(ENV_DIR):
        dirs.append(environ[ENV_DIR])
    dirs.append(os.path.join(addon_path, "lib"))
    root = clone_root(addon_path)
    if root:
        dirs.append(os.path.join(root, "build", "python"))
        others = [d for d in glob.glob(os.path.join(root, "build*", "python")) if d not in dirs]
        dirs.extend(sorted(others, key=os.path.getmtime, reverse=True))
    return [d for d in dirs if _has_module(d)]


def describe_search(addon_path=None):
    """A sentence for the error shown when the module is missing."""
    addon_path = addon_path or addon_dir()
    places = ["PYTHONPATH", "$" + ENV_DIR, os.path.join(addon_path, "lib")]
    root = clone_root(addon_path)
    if root:
        places.append(os.path.join(root, "build*", "python"))
    return ("the native module 'sdfdisplace' was not found (looked in: %s). Build the project "
            "(make build) or install the add-on zip that contains it" % ", ".join(places))


def numpy_problem(version):
    """Why the native module cannot work with numpy `version`, or None. It is built with
    Debian's pybind11 2.10, whose array type checks predate numpy 2 (seen with Blender 4.2's
    bpy under numpy 2.4: 'expected a uint8 ... array, got dtype('uint8')')."""
    major = int(str(version).split(".")[0])
    if major >= 2:
        return ("this Blender's Python has numpy %s; the native module 'sdfdisplace' (pybind11 2.10) "
                "exchanges arrays with numpy 1.x only (as Debian's Blender 3.4 and the bpy 5.0.1 wheel have)" % version)
    return None
