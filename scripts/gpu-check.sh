#!/usr/bin/env bash
# The CUDA device's check on a machine with an NVIDIA GPU: a Release build
# with -DSDF_CUDA=ON in build-gpu/, the CUDA tests (the same hits as the
# Embree device on 1e5 rays per operator, images within the tolerance of
# tests/cpp/device_compare.h, no non-finite pixel; none may skip) and the GPU
# benchmark at 1920x1080, 4 spp. Everything goes to one results folder.
#
# Usage, from the repository root:  scripts/gpu-check.sh [RESULTS_DIR]
#   RESULTS_DIR   default: $OUT if set, else gpu-results/
#   GPU_CHECK_BUDGET  seconds for the whole check, build included (default 470,
#                     under 8 minutes); each step gets what is left of it.
#   GPU_CHECK_JOBS    build jobs (default 16)
#   GPU_CHECK_MODELS  folder with suzanne.glb, stanford-bunny.glb, fandisk.glb
#                     (default ../shared/data/models, else shared/data/models)
# Exit status: 0 all passed; 1 a test or the benchmark failed; 2 the build
# failed; 3 tools, packages or models are missing; 4 no usable GPU; 124 out
# of time.
set -uo pipefail

repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
results=${1:-${OUT:-gpu-results}}
mkdir -p "$results"
results=$(cd "$results" && pwd)
budget=${GPU_CHECK_BUDGET:-470}
jobs=${GPU_CHECK_JOBS:-16}
start=$(date +%s)
summary="$results/summary.txt"
: > "$summary"

say() { echo "[gpu-check +$(( $(date +%s) - start ))s] $*" | tee -a "$summary"; }
left() { echo $(( budget - ($(date +%s) - start) )); }
# step NAME LOG CMD...: runs CMD with the time left, its output in LOG.
step() {
  local name=$1 log=$2 rem
  shift 2
  rem=$(left)
  if [ "$rem" -le 5 ]; then
    say "$name: not started, the ${budget}s budget is spent"
    exit 124
  fi
  say "$name (up to ${rem}s, log $(basename "$log"))"
  timeout -k 10 "$rem" "$@" > "$log" 2>&1
  local rc=$?
  [ "$rc" -eq 124 ] && say "$name: out of time after ${rem}s"
  return "$rc"
}

# --- what the check needs ---------------------------------------------------
missing=()
for tool in cmake ninja g++ timeout; do command -v "$tool" > /dev/null || missing+=("$tool"); done
nvcc=$(command -v nvcc || echo /usr/local/cuda/bin/nvcc)
[ -x "$nvcc" ] || missing+=("nvcc (the CUDA toolkit: put its bin/ on PATH)")
packages=(libembree-dev libtbb-dev libopenimageio-dev libtinygltf-dev nlohmann-json3-dev libcli11-dev libgtest-dev)
if command -v dpkg-query > /dev/null; then
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2> /dev/null | grep -q "install ok installed" || missing+=("$p")
  done
else
  say "no dpkg-query: not checking the Debian packages (${packages[*]}); CMake will name what it cannot find"
fi
# The models: GPU_CHECK_MODELS, else ../shared/data/models (the tests'
# default, tests/CMakeLists.txt), else shared/data/models in the repository.
models=${GPU_CHECK_MODELS:-$repo/../shared/data/models}
if [ -z "${GPU_CHECK_MODELS:-}" ] && [ ! -d "$models" ] && [ -d "$repo/shared/data/models" ]; then
  models="$repo/shared/data/models"
fi
models=$(cd "$models" 2> /dev/null && pwd || echo "$models")
for m in suzanne stanford-bunny fandisk; do
  [ -f "$models/$m.glb" ] || missing+=("model $models/$m.glb")
done
if [ ${#missing[@]} -gt 0 ]; then
  say "missing: ${missing[*]}"
  [[ " ${missing[*]}" == *" model "* ]] && say "models: copy them there or set GPU_CHECK_MODELS to their folder"
  [[ " ${missing[*]}" =~ \ (lib|cmake|ninja|g\+\+) ]] &&
    say "Debian packages and tools: scripts/install-deps.sh installs them (apt-get, needs root or sudo)"
  exit 3
fi

# --- the GPU --------------------------------------------------------------
if ! command -v nvidia-smi > /dev/null; then
  say "no NVIDIA GPU: nvidia-smi is not installed (no driver)"
  exit 4
fi
if ! timeout 30 nvidia-smi > "$results/nvidia-smi.txt" 2>&1; then
  say "no usable NVIDIA GPU: nvidia-smi failed: $(head -n 1 "$results/nvidia-smi.txt")"
  exit 4
fi
timeout 30 nvidia-smi --query-gpu=name,driver_version,memory.total,compute_cap --format=csv,noheader \
  >> "$summary" 2>&1 || true
"$nvcc" --version | tail -n 1 >> "$summary"

# --- build ----------------------------------------------------------------
# Only this GPU's architecture (compute capability 9.0 -> 90), the fastest
# build; the project's default (80;90) if nvidia-smi does not say.
arch=$(timeout 30 nvidia-smi --query-gpu=compute_cap --format=csv,noheader 2> /dev/null | head -n 1 | tr -d ' .')
[[ "$arch" =~ ^[0-9]+$ ]] || arch="80;90"
say "CUDA architectures: $arch"
step "configure" "$results/configure.log" cmake -S "$repo" -B "$repo/build-gpu" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DSDF_CUDA=ON -DSDF_BUILD_PYTHON=OFF -DCMAKE_CUDA_COMPILER="$nvcc" -DCMAKE_CUDA_ARCHITECTURES="$arch" \
  -DSDF_TEST_MODELS_DIR="$models" \
  || { say "configure failed (tail of configure.log:)"; tail -n 20 "$results/configure.log" | tee -a "$summary"; exit 2; }
build_start=$(date +%s)
step "build" "$results/build.log" cmake --build "$repo/build-gpu" -j "$jobs" --target sdf_tests sdfdisplace_cli \
  || { say "build failed (tail of build.log:)"; tail -n 30 "$results/build.log" | tee -a "$summary"; exit 2; }
say "built in $(( $(date +%s) - build_start ))s"

status=0
# --- the CUDA tests ---------------------------------------------------------
# On a GPU machine none of them may skip; the no-GPU error test is the one
# that cannot run here, so it is left out.
step "CUDA tests" "$results/cuda_tests.log" "$repo/build-gpu/tests/sdf_tests" \
  --gtest_filter='*CudaDevice*:-CudaDevice.UnavailableDeviceIsAClearError' \
  --gtest_output="xml:$results/cuda_tests.xml"
rc=$?
grep -E "^\[ +(OK|FAILED|SKIPPED) +\]|^  cuda " "$results/cuda_tests.log" >> "$summary"
if [ "$rc" -ne 0 ]; then
  say "CUDA tests FAILED (exit $rc)"
  status=1
elif grep -q "^\[  SKIPPED \]" "$results/cuda_tests.log"; then
  say "CUDA tests skipped on a GPU machine: counted as a failure"
  status=1
else
  say "CUDA tests passed"
fi

# --- the benchmark ----------------------------------------------------------
step "bench (cuda, 1920x1080, 4 spp, 3 runs, all models)" "$results/bench_cuda.log" \
  "$repo/build-gpu/sdfdisplace" bench --device cuda --size 1920x1080 --spp 4 --runs 3 \
  --models-dir "$models" --json "$results/bench_cuda.json"
rc=$?
cat "$results/bench_cuda.log" >> "$summary"
if [ "$rc" -ne 0 ]; then
  say "bench FAILED (exit $rc)"
  status=1
fi
# The bunny against the CPU (its large amplitudes are the hardest cases):
# only with time to spare, as the Embree runs take the CPU's time.
if [ "$(left)" -gt 90 ]; then
  step "bench (cuda vs embree, stanford-bunny, 1920x1080, 4 spp, 1 run)" "$results/bench_bunny_vs_embree.log" \
    "$repo/build-gpu/sdfdisplace" bench --device cuda --vs-embree --models stanford-bunny --size 1920x1080 \
    --spp 4 --runs 1 --models-dir "$models" --json "$results/bench_bunny_vs_embree.json"
  rc=$?
  cat "$results/bench_bunny_vs_embree.log" >> "$summary"
  # Out of time here is no failure: the measurement above is complete.
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 124 ]; then
    say "bench vs embree FAILED (exit $rc)"
    status=1
  fi
else
  say "bench vs embree: skipped, $(left)s left of the budget"
fi

say "done in $(( $(date +%s) - start ))s, exit $status; results in $results"
exit "$status"
