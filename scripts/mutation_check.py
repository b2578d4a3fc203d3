#!/usr/bin/env python3
"""Shows that the bad-file corpus guards its checks: each mutation below turns
one loader check off in a private copy of the committed tree (git archive HEAD,
never the working tree), rebuilds the command line there, and requires the
corpus cases that check guards to FAIL through the CLI (make_bad_corpus.py
--check-cli). The unmutated copy must pass every case first.

  scripts/mutation_check.py [--work DIR] [--jobs N] [--only NAME ...]

Takes ~3 minutes on 2 cores (one build of the CLI, then one file and a link
per mutation). Exit code 0 when every mutation is caught.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import make_bad_corpus  # noqa: E402

# (name, file, text to replace, replacement, corpus cases that must fail)
MUTATIONS = [
    ("jpeg structure check", "kernel/scene/gltf_loader_io.cpp",
     "problem = image_check::jpeg_problem(bytes, size);", 'problem = "";',
     ["jpeg_truncated_header.gltf", "jpeg_truncated_scan.gltf", "jpeg_bad_marker_length.gltf",
      "jpeg_marker_length_below_2.gltf", "jpeg_no_frame.gltf", "jpeg_bad_huffman_counts.gltf"]),
    ("png structure check", "kernel/scene/gltf_loader_io.cpp",
     "problem = image_check::png_problem(bytes, size);", 'problem = "";',
     ["fuzz_png_chunk_past_end.gltf", "fuzz_png_bad_crc.gltf"]),
    ("bufferView image bounds", "kernel/scene/gltf_loader_io.cpp",
     "if (view.byteOffset > data.size() || view.byteLength > data.size() - view.byteOffset) {",
     "if (false) {", ["fuzz_jpeg_view_past_buffer.glb"]),
    ("geometry budget", "kernel/scene/gltf_loader.cpp",
     "if (used_bytes > budget_bytes)", "if (false)", ["many_copies.glb"]),
    ("node cycles", "kernel/scene/gltf_loader.cpp",
     "if (on_path[size_t(index)]) fail(", "if (false) fail(", ["cycle.gltf", "self_child.gltf"]),
    ("accessor bounds", "kernel/scene/gltf_accessor.cpp",
     "(v.count - 1) > (span - acc.byteOffset - element) / v.stride)", "false)",
     ["count_past_view.gltf", "count_overflow.gltf", "count_u64_max.gltf"]),
    ("shell syntax in URIs", "kernel/scene/gltf_loader_io.cpp",
     "if (uri.find_first_of(\"$`;|&<>*?\\\\\\\"'{}\") != std::string::npos)", "if (false)",
     ["uri_shell_subst.gltf", "uri_backtick.gltf", "uri_semicolon.gltf", "uri_glob.gltf", "image_uri_shell.gltf"]),
    ("degenerate triangles", "kernel/scene/gltf_loader.cpp",
     "for (Mesh& m : scene.meshes) dropped += drop_bad_triangles(m);", "",
     ["degenerate_only.gltf", "nan_and_valid.gltf"]),
]


def run(cmd, **kw):
    return subprocess.run(cmd, check=True, **kw)


def build(src, jobs):
    run(["cmake", "--build", os.path.join(src, "build"), "--target", "sdfdisplace_cli", "-j", str(jobs)],
        stdout=subprocess.DEVNULL)
    return os.path.join(src, "build", "sdfdisplace")


def check(binary, names):
    """The cases of `names` that fail through the CLI (quietly)."""
    corpus = os.path.join(REPO, "tests", "data", "bad")
    failing = []
    for name in names:
        with open(os.devnull, "w") as null:
            saved, sys.stdout = sys.stdout, null
            try:
                # A mutated loader may accept a bomb: a case still running after 30 s fails.
                code = make_bad_corpus.check_cli(binary, corpus, only=[name], timeout=30)
            finally:
                sys.stdout = saved
        if code:
            failing.append(name)
    return failing


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--work", help="folder for the copy and its build (default: a temporary one)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", nargs="*", help="mutation names to run (default: all)")
    args = ap.parse_args()
    work = args.work or tempfile.mkdtemp(prefix="sdf_mutation_")
    src = os.path.join(work, "src")
    os.makedirs(src, exist_ok=True)
    archive = subprocess.run(["git", "-C", REPO, "archive", "HEAD"], check=True, capture_output=True).stdout
    run(["tar", "-x", "-m", "-C", src], input=archive)  # -m: new mtimes, so a reused build recompiles
    run(["cmake", "-S", src, "-B", os.path.join(src, "build"), "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
         "-DSDF_BUILD_TESTS=OFF", "-DSDF_BUILD_PYTHON=OFF"], stdout=subprocess.DEVNULL)
    mutations = [m for m in MUTATIONS if not args.only or m[0] in args.only]
    binary = build(src, args.jobs)
    every = sorted({n for m in mutations for n in m[4]})
    broken = check(binary, every)
    if broken:
        print("the unmutated build already fails:", " ".join(broken))
        return 1
    missed = 0
    for name, rel, old, new, cases in mutations:
        path = os.path.join(src, rel)
        with open(path) as f:
            original = f.read()
        if original.count(old) != 1:
            print("%-26s cannot apply: the text to replace occurs %d times in %s" % (name, original.count(old), rel))
            missed += 1
            continue
        with open(path, "w") as f:
            f.write(original.replace(old, new))
        try:
            failing = check(build(src, args.jobs), cases)
        finally:
            with open(path, "w") as f:
                f.write(original)
        caught = failing == cases
        missed += not caught
        print("%-26s %s: %d of %d guarding cases fail%s" % (
            name, "caught" if caught else "MISSED", len(failing), len(cases),
            "" if caught else " (still passing: %s)" % " ".join(sorted(set(cases) - set(failing)))))
    if not args.work:
        shutil.rmtree(work, ignore_errors=True)
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
