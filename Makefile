# Entry points; the work is in tools/ so each step also runs by hand.
PY := build/venv/bin/python

.PHONY: setup demo test test-long lint lock check-lock test-python test-native test-fuzz bench sanitize clean

setup:  ## Debian packages, venv, the locked Python packages (requirements/lock.txt), the project with its native module
	bash tools/setup.sh

lock:  ## rewrite requirements/lock.txt after a change of pyproject.toml or requirements/tools.in (UPGRADE=1: newest versions)
	UPGRADE=$(UPGRADE) $(PY) tools/lock.py

check-lock:  ## fails while the lock and pyproject.toml disagree (part of make test too)
	$(PY) -m pytest -q tests/test_lock.py

demo: setup  ## the main job: simulate a street, run the shipped model, score and draw it (out/demo)
	$(PY) -m cad_train.reports.demo --out out/demo

test: setup lint test-native test-fuzz test-python  ## everything CI runs; pytest last, so its summary closes the log

lint:
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

test-python:  ## the tests that need no ROS master nor the wall clock in two processes, then the others alone
	$(PY) -m pytest -n 2 --dist loadfile -m "not ros and not realtime and not long"
	$(PY) -m pytest -m "(ros or realtime) and not long"

test-long: setup  ## what is too long for make test (about 45 min): the 30-minute soak, 10-minute fuzz runs of each harness
	$(PY) -m pytest -m long
	bash tools/fuzz.sh 600

test-fuzz:  ## a short libFuzzer run of the PointCloud2 decoder and the pillarizer (ASan + UBSan); longer: bash tools/fuzz.sh 600
	bash tools/fuzz.sh 10

test-native:  ## the C++ tests (PCL adapter, core error paths) through ctest
	cmake -S . -B build/ctest -DCAD_BUILD_TESTS=ON -DCAD_WITH_PCL=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
	cmake --build build/ctest -j2
	ctest --test-dir build/ctest --output-on-failure

bench: setup  ## benchmarks; figures go to docs/benchmarks.md by hand
	$(PY) -m benchmarks.bench_pillarize
	$(PY) -m benchmarks.bench_raycast
	$(PY) -m benchmarks.bench_inference
	$(PY) -m benchmarks.bench_train
	$(PY) -m benchmarks.bench_node_latency
	$(PY) -m benchmarks.bench_node_realtime
	$(PY) -m benchmarks.bench_autolabel

sanitize: setup  ## the native tests and the Python tests of the native code under ASan + UBSan
	bash tools/sanitize.sh

clean:
	rm -rf build/cp* build/ctest build/asan build/fuzz
