"""Blender's render statistics lines (printed on stdout in background mode), without bpy.

    Fra:1 Mem:151.28M (Peak 208.95M) | Time:00:02.47 | Mem:60.33M, Peak:61.86M | Scene, ViewLayer | Sample 16/16

The first Mem/Peak is Blender's own allocator, the second Cycles' device memory.
(Blender 3.4's render_stats handler gets no text, so the log is read instead.)
"""
import re

_UNITS = {"K": 1.0 / 1024.0, "M": 1.0, "G": 1024.0}


def _megabytes(text):
    return float(text[:-1]) * _UNITS.get(text[-1], 1.0)


def parse_stats(line):
    """{blender_peak_mb, cycles_peak_mb, time_seconds} found in one stats line."""
    out = {}
    m = re.search(r"\(Peak ([\d.]+[KMG])\)", line)
    if m:
        out["blender_peak_mb"] = _megabytes(m.group(1))
    m = re.search(r"Peak:\s*([\d.]+[KMG])", line)
    if m:
        out["cycles_peak_mb"] = _megabytes(m.group(1))
    m = re.search(r"Time:(\d+):(\d+(?:\.\d+)?)", line)
    if m:
        out["time_seconds"] = 60.0 * int(m.group(1)) + float(m.group(2))
    return out


def last_stats(text):
    """The figures of the last 'Fra:' line of a log that has a peak figure, and the line."""
    for line in reversed(text.splitlines()):
        if line.startswith("Fra:"):
            parsed = parse_stats(line)
            if "cycles_peak_mb" in parsed or "blender_peak_mb" in parsed:
                parsed["line"] = line.strip()
                return parsed
    return {}


class DevicePeak:
    """A render_stats handler: the largest device memory ('Mem: 60.3M', Cycles' own figure) in
    the stats texts Blender passes it. Blender 5.x passes the text (without a peak figure and
    without printing a 'Fra:' line when it runs as a Python module); 3.4 passes none, and its
    log's 'Fra:' lines serve instead (last_stats)."""

    def __init__(self):
        self.peak_mb = None

    def __call__(self, text=None, *_):
        m = re.search(r"(?:^|\|)\s*Mem:\s*([\d.]+[KMG])", text) if isinstance(text, str) else None
        if m:
            mb = _megabytes(m.group(1))
            self.peak_mb = mb if self.peak_mb is None else max(self.peak_mb, mb)
