"""Peak memory of a stretch of work in this process (Linux), without bpy.

PeakTracker() resets the kernel's peak resident set size (VmHWM) by writing 5 to
/proc/self/clear_refs and notes the resident size then; peak_increase() is how far
the peak rose above that since. None where /proc does not allow it.
"""


def _status_kb(field):
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith(field + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def peak_rss_bytes():
    kb = _status_kb("VmHWM")
    return None if kb is None else kb * 1024


class PeakTracker:
    def __init__(self):
        self.ok = True
        try:
            with open("/proc/self/clear_refs", "w") as f:
                f.write("5")
        except OSError:
            self.ok = False
        kb = _status_kb("VmRSS")
        self.base = None if kb is None else kb * 1024

    def peak_increase(self):
        peak = peak_rss_bytes()
        if not self.ok or peak is None or self.base is None:
            return None
        return max(peak - self.base, 0)
