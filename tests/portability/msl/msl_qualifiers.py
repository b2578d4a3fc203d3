#!/usr/bin/env python3
"""Every reference and pointer in the kernel core names its address space.

MSL rejects a reference or pointer type without an address space. The clang
check (core_compiles_as_msl) catches the ones bound to device or constant
memory, but not a missing `thread`: its thread space is clang's default, the
one locals live in. This lint covers that: in every declaration of the files
given, a `T&` or `T*` whose T is a type (a core struct, a vector or scalar
type, a template parameter) must have SDF_PRIVATE, SDF_GLOBAL, SDF_CONSTANT or
an MSL space (thread, device, constant, ray_data) among the words before it.

    msl_qualifiers.py FILE...   (exit 1 and one line per finding)
"""
import re
import sys

SPACES = {"SDF_PRIVATE", "SDF_GLOBAL", "SDF_CONSTANT", "thread", "device", "constant", "threadgroup", "ray_data"}
BUILTIN = ("float int uint bool char void uint32_t int32_t uint8_t uint16_t float2 float3 float4 int2 int3 int4 "
           "uint2 uint3 uint4 lanes_f lanes_u lanes_i").split()


def on_metal(line):
    """Whether a Metal build takes an #if / #elif branch: False, True, or None (not about the backend)."""
    if "__CUDACC__" in line or re.search(r"!\s*defined\s*\(\s*__METAL_VERSION__", line):
        return False
    return True if "__METAL_VERSION__" in line else None


def strip_comments(text):
    text = re.sub(r"/\*.*?\*/", lambda m: "\n" * m.group(0).count("\n"), text, flags=re.S)
    return re.sub(r"//[^\n]*", "", text)


def metal_lines(text):
    """The lines a Metal build compiles: blanks the CUDA- and host-only #if branches and the directives."""
    out, stack = [], []  # per #if level: [skipped, a Metal branch was taken]
    for line in text.split("\n"):
        s = line.strip()
        if s.startswith("#if"):
            v = on_metal(s)
            stack.append([v is False, v is True])
        elif s.startswith("#elif") and stack:
            v = on_metal(s)
            stack[-1] = [True, True] if stack[-1][1] else [v is False, v is True]
        elif s.startswith("#else") and stack:
            stack[-1][0] = stack[-1][1]
        elif s.startswith("#endif") and stack:
            stack.pop()
        out.append("" if s.startswith("#") or any(level[0] for level in stack) else line)
    return out


def main(paths):
    texts = {p: strip_comments(open(p).read()) for p in paths}
    types = set(BUILTIN)
    for t in texts.values():
        types.update(re.findall(r"\b(?:struct|class)\s+(\w+)", t))
        types.update(re.findall(r"\btypedef\s+[\w\s]+?\s(\w+)\s*;", t))
    decl = re.compile(r"\b(" + "|".join(sorted(types, key=len, reverse=True)) + r")\s*([&*])(?!=)\s*(?:const\s+)?\w")
    findings = 0
    for path, text in texts.items():
        for no, line in enumerate(metal_lines(text), 1):
            for m in decl.finditer(line):
                # The words of this declaration before the type: back to a ( , ; { or line start.
                before = re.split(r"[(,;{}]", line[: m.start()])[-1]
                words = set(re.findall(r"\w+", before))
                if words & SPACES or "return" in words or "sizeof" in words:
                    continue
                if re.search(r"[=<>+\-/?:]\s*$", before):  # an expression such as `a = (float*)b` or `x * y`
                    continue
                print(f"{path}:{no}: '{m.group(1)}{m.group(2)}' names no address space")
                findings += 1
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
