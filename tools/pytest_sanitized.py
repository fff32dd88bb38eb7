"""Runs pytest with the editable install's import hook removed, so cad_layer and cad_train come from
PYTHONPATH (the sanitizer build) rather than the normal build. Used by tools/sanitize.sh only."""

import sys

import pytest

sys.meta_path[:] = [f for f in sys.meta_path if type(f).__name__ != "ScikitBuildRedirectingFinder"]
for name in [m for m in sys.modules if m.split(".")[0] in ("cad_layer", "cad_train")]:
    del sys.modules[name]

if __name__ == "__main__":
    import cad_layer._native as native
    import cad_train.sim._raycast as raycast

    print(f"sanitized modules: {native.__file__}, {raycast.__file__}")
    sys.exit(pytest.main(sys.argv[1:]))
