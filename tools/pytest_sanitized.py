"""Runs pytest with the editable install's import hook removed, so cad_layer comes from PYTHONPATH
(the sanitizer build) rather than the normal build. Used by tools/sanitize.sh only."""

import sys

import pytest

sys.meta_path[:] = [f for f in sys.meta_path if type(f).__name__ != "ScikitBuildRedirectingFinder"]
for name in [m for m in sys.modules if m == "cad_layer" or m.startswith("cad_layer.")]:
    del sys.modules[name]

if __name__ == "__main__":
    import cad_layer._native as native

    print(f"sanitized module: {native.__file__}")
    sys.exit(pytest.main(sys.argv[1:]))
