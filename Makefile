# The two newcomer commands: `make demo` and `make test` (see README.md).
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?= -G Ninja -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE=/usr/bin/python3

.PHONY: deps deps-test configure build demo test test-asan bench clean fuzz fuzz-build fuzz-jpeg

deps:
	scripts/install-deps.sh

# The tests also run inside Blender 5 as a Python module, from a virtual environment cached
# outside the clone (scripts/bpy-venv.sh).
BPY_PYTHON ?= $(shell scripts/bpy-venv.sh --path)

deps-test:
	scripts/install-deps.sh --with-blender --with-valgrind
	scripts/bpy-venv.sh

configure:
	cmake -S . -B $(BUILD) $(CMAKE_FLAGS)

build: configure
	cmake --build $(BUILD) -j $(JOBS)

# Installs, builds and renders the built-in default scene to demo.png.
demo: deps
	$(MAKE) build
	$(BUILD)/sdfdisplace render --out demo.png

# Installs, builds and runs every test (C++, Python, Blender), then the
# sanitizer pass (test-asan).
test: deps-test
	$(MAKE) build CMAKE_FLAGS='$(CMAKE_FLAGS) -DSDF_BPY_PYTHON=$(BPY_PYTHON)'
	ctest --test-dir $(BUILD) --output-on-failure -j 1
	$(MAKE) test-asan

# AddressSanitizer + UndefinedBehaviorSanitizer build (no Python module, no
# CUDA device: nvcc's device code is not sanitized) of
# the C++ unit tests, the bad-file corpus through the CLI and one small
# render; any report fails (halt_on_error). Tests excluded under the
# sanitizers for time: ASAN_CTEST_EXCLUDE (a ctest -E regex).
ASAN_BUILD ?= build-asan
ASAN_CTEST_EXCLUDE ?= ^$$
SAN_ENV = ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:abort_on_error=0 \
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1
test-asan:
	cmake -S . -B $(ASAN_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSDF_SANITIZE=ON \
	  -DSDF_BUILD_PYTHON=OFF -DSDF_CUDA=OFF -DPython_EXECUTABLE=/usr/bin/python3
	$(SAN_ENV) cmake --build $(ASAN_BUILD) -j $(JOBS) --target sdf_tests sdfdisplace_cli
	$(SAN_ENV) ctest --test-dir $(ASAN_BUILD) --output-on-failure -j 1 -L 'cpp|robustness' -E '$(ASAN_CTEST_EXCLUDE)'
	$(SAN_ENV) $(ASAN_BUILD)/sdfdisplace render --size 48x32 --spp 2 --displace fbm --scale 0.05 --freq 6 \
	  --out $(ASAN_BUILD)/asan_render.exr

bench: deps
	$(MAKE) build
	$(BUILD)/sdfdisplace bench

clean:
	rm -rf $(BUILD)

# libFuzzer run of the scene loader for FUZZ_SECONDS (clang-14, ASan + UBSan),
# seeded with ../shared/data/models/*.glb and the tests/data/bad corpus. The
# corpus grows in $(FUZZ_BUILD)/corpus; crashes land in $(FUZZ_BUILD)/findings.
# fuzz-jpeg: the same with JPEG-heavy seeds (GLBs with a JPEG texture in the
# BIN chunk, scripts/make_bad_corpus.py --jpeg-seeds) in $(FUZZ_BUILD)/corpus-jpeg.
FUZZ_SECONDS ?= 60
FUZZ_BUILD ?= build-fuzz
FUZZ_FLAGS ?= -rss_limit_mb=2048 -timeout=10 -max_len=65536
FUZZ_RUN = cd $(FUZZ_BUILD) && ./fuzz/fuzz_gltf_loader -dict=$(CURDIR)/fuzz/gltf.dict \
  -max_total_time=$(FUZZ_SECONDS) $(FUZZ_FLAGS) -artifact_prefix=findings/
fuzz-build:
	CC=clang-14 CXX=clang++-14 cmake -S . -B $(FUZZ_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DSDF_FUZZ=ON -DSDF_BUILD_TESTS=OFF -DSDF_BUILD_PYTHON=OFF
	cmake --build $(FUZZ_BUILD) --target fuzz_gltf_loader -j $(JOBS)
	mkdir -p $(FUZZ_BUILD)/corpus $(FUZZ_BUILD)/corpus-jpeg $(FUZZ_BUILD)/seeds $(FUZZ_BUILD)/findings
	mkdir -p $(FUZZ_BUILD)/fuzz/ext_dir/subdir && cp tests/data/bad/subdir/ok.bin $(FUZZ_BUILD)/fuzz/ext_dir/subdir/

fuzz: fuzz-build
	cp ../shared/data/models/*.glb $(FUZZ_BUILD)/seeds/ 2>/dev/null || true
	cp tests/data/bad/*.gl* $(FUZZ_BUILD)/seeds/ 2>/dev/null || true
	$(FUZZ_RUN) corpus seeds

fuzz-jpeg: fuzz-build
	python3 scripts/make_bad_corpus.py --jpeg-seeds $(FUZZ_BUILD)/jpeg-seeds
	$(FUZZ_RUN) corpus-jpeg jpeg-seeds
