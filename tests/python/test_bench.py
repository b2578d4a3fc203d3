"""`sdfdisplace bench`: its ratio table and its time-to-first-pixel table (--ttfp) run, pick the
cases asked for and write what they print as JSON. Timings are not checked (tests check
correctness); the sizes and counts are."""
import json
import subprocess

import pytest

from conftest import MODELS
from test_kernel_features import _cli


def _bench(tmp_path, *args):
    if not (MODELS / "fandisk.glb").exists() or not (MODELS / "suzanne.glb").exists():
        pytest.skip(f"bench models not found in {MODELS}")
    out = tmp_path / "bench.json"
    r = subprocess.run([_cli(), "bench", "--models-dir", str(MODELS), *args, "--json", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return json.loads(out.read_text()), r.stdout


def test_ratio_table_runs_only_the_cases_asked_for(tmp_path):
    rows, text = _bench(tmp_path, "--models", "fandisk", "--size", "32x24", "--runs", "1", "--cases", "map small")
    assert [(r["model"], r["case"]) for r in rows] == [("fandisk", "map small")]
    row = rows[0]
    assert row["triangles"] == 12946 and row["rays"] >= 32 * 24
    assert row["ratio_to_triangles"] > 0 and len(row["paired_triangles_seconds"]) == 1
    assert "map small" in text and "sinxyz" not in text
    assert row["lazy_build"] is False  # the render of a finished build


def test_ttfp_table_measures_against_triangles_mode(tmp_path):
    rows, text = _bench(tmp_path, "--ttfp", "--ttfp-triangles", "4000", "--runs", "2", "--cases", "map small",
                        "fbm small")
    assert [r["case"] for r in rows] == ["triangles", "fbm small", "map small"]  # triangles always: the reference
    tris = rows[0]["triangles"]
    assert tris == 968 * 4 and all(r["triangles"] == tris for r in rows)  # 968 * 4^k <= 5/4 of the target
    assert rows[0]["ratio_to_triangles"] == 1.0
    for r in rows:
        assert len(r["seconds_runs"]) == 2 and 0 < r["build_seconds_median"] <= r["seconds_median"]
        assert r["primitive_bytes"] > 0 and r["bvh_bytes"] > 0
        phases = r["build_phase_seconds_median"]
        assert all(v >= 0 for v in phases.values()) and phases["bvh"] > 0
    # Only fbm builds shell pieces (the map builds prisms in the same phase).
    assert rows[0]["build_phase_seconds_median"]["shell_pieces"] == 0
    assert rows[1]["build_phase_seconds_median"]["shell_pieces"] > 0
    # fbm builds shell pieces, the surface-space map case prisms: both hold more than the triangles.
    assert rows[1]["primitive_bytes"] > rows[0]["primitive_bytes"]
    assert rows[2]["primitive_bytes"] > rows[0]["primitive_bytes"]
    assert "time to first pixel" in text


def test_ttfp_compact_shell_builds_fewer_pieces(tmp_path):
    # --compact-shell: the same scene with one piece per face, so less memory for the pieces
    # and their BVH; the triangles reference is built as before.
    args = ("--ttfp", "--ttfp-triangles", "4000", "--runs", "1", "--cases", "sinxyz large")
    plain, _ = _bench(tmp_path, *args)
    compact, text = _bench(tmp_path, *args, "--compact-shell")
    assert "compact shell" in text and [r["compact_shell"] for r in compact] == [True, True]
    assert compact[0]["primitive_bytes"] == plain[0]["primitive_bytes"]  # triangles mode
    assert compact[1]["primitive_bytes"] < plain[1]["primitive_bytes"]
    assert compact[1]["bvh_bytes"] < plain[1]["bvh_bytes"]


def test_ttfp_is_lazy_unless_eager_build(tmp_path):
    # The product default (lazy) unless --eager-build, for every case, the reference included.
    args = ("--ttfp", "--ttfp-triangles", "4000", "--runs", "1", "--cases", "sinxyz small")
    lazy, text = _bench(tmp_path, *args)
    assert [r["lazy_build"] for r in lazy] == [True, True] and "eager build" not in text
    eager, text = _bench(tmp_path, *args, "--eager-build")
    assert [r["case"] for r in eager] == ["triangles", "sinxyz small"]
    assert [r["lazy_build"] for r in eager] == [False, False] and "eager build" in text


def test_lazy_build_times_a_sessions_second_render(tmp_path):
    # --lazy-build: each run a session rendered twice, the second render reported.
    rows, text = _bench(tmp_path, "--models", "fandisk", "--size", "32x24", "--runs", "1", "--cases", "sinxyz small",
                        "--lazy-build")
    assert [(r["model"], r["case"], r["lazy_build"]) for r in rows] == [("fandisk", "sinxyz small", True)]
    assert rows[0]["seconds_median"] > 0 and rows[0]["rays"] >= 32 * 24
    assert len(rows[0]["paired_triangles_seconds"]) == 1  # the reference still renders once per run
    assert "lazy build (second render of a session)" in text


def test_unknown_case_is_refused(tmp_path):
    r = subprocess.run([_cli(), "bench", "--cases", "map huge"], capture_output=True, text=True)
    assert r.returncode != 0 and "map huge" in r.stderr


def test_scaling_sweeps_triangles_for_each_space():
    """`sdfdisplace scaling`: per subdivision level a triangles, a world-space and a surface-space
    row, at 968 * 4^level triangles (Suzanne's 968 flat-subdivided)."""
    if not (MODELS / "suzanne.glb").exists():
        pytest.skip(f"suzanne.glb not found in {MODELS}")
    r = subprocess.run([_cli(), "scaling", "--models-dir", str(MODELS), "--max-level", "2", "--size", "32x24"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    sweep = r.stdout.split("-- frequency")[0]
    rows = [line.rsplit(None, 9) for line in sweep.splitlines()
            if line.startswith(("triangles", "sdf small", "map small"))]
    assert [(row[0], float(row[1])) for row in rows] == [
        (name, float(968 * 4 ** level)) for level in (1, 2) for name in ("triangles", "sdf small", "map small")]
    for row in rows:
        assert float(row[3]) > 0  # us/ray
    assert all(float(row[5]) == 0 for row in rows if row[0] == "triangles")  # no marching there
    assert all(float(row[5]) > 0 for row in rows if row[0] != "triangles")
