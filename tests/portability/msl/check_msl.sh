#!/bin/sh
# The MSL portability check (ctest core_compiles_as_msl): the kernel core and
# the Metal kernels type-check as Metal Shading Language against the stand-in
# headers beside this script, and every reference and pointer in them names
# its address space. See tests/portability/README.md for what this verifies
# and what it does not.
#
#   tests/portability/msl/check_msl.sh [CLANGXX [PYTHON3]]   (from the repository root or anywhere)
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
clangxx=${1:-clang++}
python=${2:-python3}

# -nostdinc: the only headers are the core's and the stand-ins (MSL has no C
# or C++ library). -Wno-unknown-attributes: MSL's [[buffer(n)]],
# [[thread_position_in_grid]], [[intersection(...)]] etc. mean nothing to
# clang in C++ mode; every other warning is an error.
flags="-std=c++17 -fsyntax-only -nostdinc -nostdinc++ -D__METAL_VERSION__=300 -Wall -Wextra -Werror
  -Wno-unknown-attributes -I $here -I $root/kernel -x c++"

status=0
for src in "$here/core_msl_check.metal" "$root/kernel/device/metal/sdf_kernels.metal"; do
  [ -f "$src" ] || continue
  if $clangxx $flags "$src"; then
    echo "MSL type-check passed: ${src#$root/}"
  else
    echo "MSL type-check FAILED: ${src#$root/}"
    status=1
  fi
done

# The host's view of the structs the Metal host code and kernels share: the
# same layout asserts as C++.
bindings="$root/kernel/device/metal/metal_bindings.h"
if [ -f "$bindings" ]; then
  if echo "#include \"device/metal/metal_bindings.h\"" |
      $clangxx -std=c++17 -fsyntax-only -Wall -Wextra -Werror -I "$root/kernel" -x c++ -; then
    echo "C++ layout asserts passed: ${bindings#$root/}"
  else
    echo "C++ layout asserts FAILED: ${bindings#$root/}"
    status=1
  fi
fi

sources=$(ls "$root"/kernel/core/*.h "$root"/kernel/device/metal/metal_bindings.h "$root"/kernel/device/metal/*.metal 2>/dev/null || true)
if $python "$here/msl_qualifiers.py" $sources; then
  echo "address spaces named on every reference and pointer: kernel/core, kernel/device/metal"
else
  status=1
fi
exit $status
