"""The displacement operators of kernel/core/displacement.h as Cycles shader node graphs.

A graph is plain data (built and evaluated here without bpy, instantiated by
cycles_setup.py):

    {"nodes": [{"name": str, "type": TYPE, "op": str (MATH / VECTOR_MATH), "props": {...},
                "inputs": {socket: constant | (node name, output socket)}}, ...],
     "output": (node name, output socket)}   # the displacement height r - h(p)

TYPE is one of GEOMETRY (output "Position"), SEPXYZ, MATH, VECTOR_MATH, NOISE, VORONOI;
sockets are input indices (ints) or names. Position is the world-space point, so
a Displacement node in World space with midlevel 0 and scale 1 moves the surface
by r - h(p) along the normal, as the SDF surface F = DE - r + h = 0 does.

How close each operator gets (the kernel's noise is not Cycles' noise):
- sinxyz: exact, h = scale sin(f x) sin(f y) sin(f z).
- fbm, ridged: the same octave sum (frequencies freq lacunarity^k, weights gain^k,
  normalised by sum |gain^k|, ridged terms 2|n| - 1) over Cycles' Perlin noise
  (Noise Texture, Detail 0: n = 2 Fac - 1) instead of the kernel's diagonal-gradient
  noise, with other per-octave offsets: same amplitude, frequency and character,
  different pattern.
- cells: h = scale (1 - 2 F1 / Gmax) with Cycles' Voronoi F1 (Euclidean, randomness
  1, one jittered feature per cell, as the kernel), another hash: same cell size and
  profile, different cells. The kernel caps F1 at the distance to the 27-cell
  neighbourhood (a rare difference where the nearest feature is two cells away).
"""
import math

import numpy as np

CELL_MAX = 1.26794919  # kernel/core/noise.h SDF_CELL_MAX = 3 - sqrt(3)
OPS = ("none", "sinxyz", "fbm", "cells", "ridged")


class _Graph:
    def __init__(self):
        self.nodes = []

    def add(self, type_, inputs=None, op=None, props=None):
        name = "%s_%d" % (type_.lower(), len(self.nodes))
        node = {"name": name, "type": type_, "inputs": dict(inputs or {})}
        if op:
            node["op"] = op
        if props:
            node["props"] = dict(props)
        self.nodes.append(node)
        return name

    def math(self, op, a, b=0.0, c=0.0):
        return (self.add("MATH", {0: a, 1: b, 2: c}, op=op), "Value")

    def vmath(self, op, a, b=(0.0, 0.0, 0.0), scale=1.0):
        out = "Value" if op in ("DOT_PRODUCT", "LENGTH", "DISTANCE") else "Vector"
        return (self.add("VECTOR_MATH", {0: a, 1: b, 3: scale}, op=op), out)


def octave_offset(seed, k):
    """A fixed lattice offset for octave k (decorrelates octaves whose lattices would
    otherwise share the origin, as the kernel's octave_shift does)."""
    g = (math.sqrt(5.0) - 1.0) / 2.0
    base = (int(seed) * 0.7548776662 + (k + 1) * g) % 1.0
    return (64.0 * base, 64.0 * ((base + 0.5698402910) % 1.0), 64.0 * ((base + 0.2871928) % 1.0))


def displacement_graph(op="sinxyz", scale=0.01, freq=40.0, offset=None, octaves=4, lacunarity=2.0, gain=0.5,
                       seed=0):
    """The node graph computing the height r - h(p) for one operator (offset None: r = |scale|)."""
    if op not in OPS:
        raise ValueError("op: unknown operator %r (use %s)" % (op, ", ".join(OPS)))
    H = abs(float(scale)) if op != "none" else 0.0
    r = H if offset is None else float(offset)
    g = _Graph()
    pos = (g.add("GEOMETRY"), "Position")
    s = float(scale)
    if op == "none":
        h = None
    elif op == "sinxyz":
        sep = g.add("SEPXYZ", {0: pos})
        sines = [g.math("SINE", g.math("MULTIPLY", (sep, axis), float(freq))) for axis in ("X", "Y", "Z")]
        h = g.math("MULTIPLY", g.math("MULTIPLY", g.math("MULTIPLY", sines[0], sines[1]), sines[2]), s)
    elif op in ("fbm", "ridged"):
        n = min(max(int(octaves), 1), 16)
        w, f, w_sum, total = 1.0, float(freq), 0.0, None
        for k in range(n):
            p = g.vmath("ADD", g.vmath("SCALE", pos, scale=f), octave_offset(seed, k))
            noise = (g.add("NOISE", {"Vector": p, "Scale": 1.0, "Detail": 0.0, "Roughness": 0.5,
                                     "Distortion": 0.0}, props={"noise_dimensions": "3D"}), "Fac")
            term = g.math("MULTIPLY_ADD", noise, 2.0, -1.0)  # n in [-1, 1]
            if op == "ridged":
                term = g.math("MULTIPLY_ADD", g.math("ABSOLUTE", term), 2.0, -1.0)
            term = g.math("MULTIPLY", term, w)
            total = term if total is None else g.math("ADD", total, term)
            w_sum += abs(w)
            w *= float(gain)
            f *= float(lacunarity)
        h = g.math("MULTIPLY", total, s / w_sum)
    else:  # cells
        p = pos if int(seed) == 0 else g.vmath("ADD", pos, octave_offset(seed, 0))
        vor = (g.add("VORONOI", {"Vector": p, "Scale": float(freq), "Randomness": 1.0},
                     props={"voronoi_dimensions": "3D", "feature": "F1", "distance": "EUCLIDEAN"}), "Distance")
        h = g.math("MULTIPLY_ADD", vor, -2.0 * s / CELL_MAX, s)
    if h is None:
        height = g.math("ADD", r, 0.0)
    else:
        h = g.math("MINIMUM", g.math("MAXIMUM", h, -H), H)  # the kernel clamps h to [-H, H]
        height = g.math("SUBTRACT", r, h)
    return {"nodes": g.nodes, "output": height, "offset": r, "bound": H}


# --- evaluation (tests, and checking a graph against the kernel's operator) ------------

_MATH = {
    "ADD": lambda a, b, c: a + b,
    "SUBTRACT": lambda a, b, c: a - b,
    "MULTIPLY": lambda a, b, c: a * b,
    "MULTIPLY_ADD": lambda a, b, c: a * b + c,
    "SINE": lambda a, b, c: np.sin(a),
    "ABSOLUTE": lambda a, b, c: np.abs(a),
    "MINIMUM": lambda a, b, c: np.minimum(a, b),
    "MAXIMUM": lambda a, b, c: np.maximum(a, b),
}


def evaluate_graph(graph, points, noise=None, voronoi=None):
    """Evaluates `graph` at world points (N, 3). noise(p (N,3)) -> Fac and voronoi(p) ->
    Distance stand in for Cycles' textures (p already multiplied by the node's Scale)."""
    points = np.asarray(points, dtype=np.float64)
    values = {}

    def get(spec, vector):
        if isinstance(spec, tuple) and len(spec) == 2 and isinstance(spec[0], str):
            v = values[spec]
        else:
            v = np.asarray(spec, dtype=np.float64)
        if vector and v.ndim == 1 and v.shape == (3,):
            v = np.broadcast_to(v, points.shape)
        return v

    for node in graph["nodes"]:
        t, name, ins = node["type"], node["name"], node["inputs"]
        if t == "GEOMETRY":
            values[(name, "Position")] = points
        elif t == "SEPXYZ":
            v = get(ins[0], True)
            for i, axis in enumerate("XYZ"):
                values[(name, axis)] = v[:, i]
        elif t == "MATH":
            a, b, c = (get(ins.get(i, 0.0), False) for i in range(3))
            values[(name, "Value")] = _MATH[node["op"]](a, b, c)
        elif t == "VECTOR_MATH":
            a, b = get(ins[0], True), get(ins.get(1, (0.0, 0.0, 0.0)), True)
            if node["op"] == "ADD":
                values[(name, "Vector")] = a + b
            elif node["op"] == "SCALE":
                values[(name, "Vector")] = a * float(ins.get(3, 1.0))
            else:
                raise ValueError("evaluate_graph: vector op %s" % node["op"])
        elif t == "NOISE":
            values[(name, "Fac")] = noise(get(ins["Vector"], True) * float(ins.get("Scale", 5.0)))
        elif t == "VORONOI":
            values[(name, "Distance")] = voronoi(get(ins["Vector"], True) * float(ins.get("Scale", 5.0)))
        else:
            raise ValueError("evaluate_graph: node type %s" % t)
    out = values[graph["output"]]
    return np.broadcast_to(out, points.shape[:1]).astype(np.float64)
