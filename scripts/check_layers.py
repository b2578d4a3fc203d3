#!/usr/bin/env python3
"""Checks that every #include in kernel/ points at its own layer or one below it.

The layers (CMakeLists.txt builds one target each and links only downwards):
    core  <-  scene  <-  host  <-  io
                         host  <-  device/cpu, device/cuda, device/metal  <-  session  <-  app
core is the header-only device code; it includes only itself (by bare file name). A file
that includes upwards (host reading a device header, io reading the session) is reported with
its line, and the exit status is 1.
"""
import pathlib
import re
import sys

ALLOWED = {
    "core": set(),
    "scene": {"core", "scene"},
    "host": {"core", "scene", "host"},
    "io": {"core", "scene", "host", "io"},
    "device/cpu": {"core", "scene", "host", "device/cpu"},
    "device/cuda": {"core", "scene", "host", "device/cuda"},
    "device/metal": {"core", "scene", "host", "device/metal"},
    "session": {"core", "scene", "host", "io", "device/cpu", "device/cuda", "device/metal", "session"},
    "app": {"core", "scene", "host", "io", "device/cpu", "device/cuda", "device/metal", "session", "app"},
}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')


def layer_of(rel):
    """The layer of a path relative to kernel/ ('device/cpu/x.cpp' -> 'device/cpu')."""
    parts = rel.split("/")
    if parts[0] == "device" and len(parts) > 2:
        return "device/" + parts[1]
    return parts[0] if len(parts) > 1 else None


def main(kernel):
    problems = []
    for path in sorted(kernel.rglob("*")):
        if path.suffix not in {".h", ".cpp", ".cu", ".mm", ".metal"}:
            continue
        rel = path.relative_to(kernel).as_posix()
        layer = layer_of(rel)
        if layer not in ALLOWED:
            continue
        for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            target = m.group(1)
            if "/" not in target:
                continue  # the same folder
            target_layer = layer_of(target)
            if layer == "core" or target_layer not in ALLOWED[layer]:
                problems.append(f"kernel/{rel}:{number}: layer '{layer}' includes \"{target}\" "
                                f"(layer '{target_layer}'), which is not below it")
    for p in problems:
        print(p)
    print(f"{len(problems)} include(s) across layers" if problems else "layers: every include points down")
    return 1 if problems else 0


if __name__ == "__main__":
    root = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parent.parent
    sys.exit(main(root / "kernel"))
