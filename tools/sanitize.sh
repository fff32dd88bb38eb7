#!/usr/bin/env bash
# Builds the core, its C++ tests and the Python module with ASan + UBSan (build/asan) and runs the
# C++ tests and the Python tests of the native code against that module.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=build/venv/bin/python
BUILD=build/asan

cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCAD_SANITIZE=ON -DCAD_BUILD_TESTS=ON -DCAD_WITH_PCL=ON \
  -DCAD_BUILD_PYTHON=ON -DPython_EXECUTABLE="$PY" -Dpybind11_DIR="$("$PY" -m pybind11 --cmakedir)" >/dev/null
cmake --build "$BUILD" -j2
ctest --test-dir "$BUILD" --output-on-failure

# A copy of the Python package with the sanitized module, found before the editable install.
rm -rf "$BUILD/pkg" && mkdir -p "$BUILD/pkg/cad_layer"
cp cad_layer/*.py "$BUILD/pkg/cad_layer/" && cp -r cad_train "$BUILD/pkg/"
cp "$BUILD"/_native*.so "$BUILD/pkg/cad_layer/" && cp "$BUILD"/_raycast*.so "$BUILD/pkg/cad_train/sim/"

# Python is not built with ASan, so the runtime is preloaded; CPython's own allocations are not
# leak-checked (they are freed at exit by design, not before).
export LD_PRELOAD="$(g++ -print-file-name=libasan.so):$(g++ -print-file-name=libubsan.so)"
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export PYTHONPATH="$BUILD/pkg"
"$PY" tools/pytest_sanitized.py -q -p no:cacheprovider --import-mode=append \
  tests/test_pillarize.py tests/test_pointcloud2.py tests/test_raycast.py tests/test_sim_scan.py
