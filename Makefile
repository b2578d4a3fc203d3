# The two newcomer commands: `make demo` and `make test` (see README.md).
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?= -G Ninja -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE=/usr/bin/python3

.PHONY: deps deps-test configure build demo test bench clean

deps:
	scripts/install-deps.sh

deps-test:
	scripts/install-deps.sh --with-blender

configure:
	cmake -S . -B $(BUILD) $(CMAKE_FLAGS)

build: configure
	cmake --build $(BUILD) -j $(JOBS)

# Installs, builds and renders the built-in default scene to demo.png.
demo: deps
	$(MAKE) build
	$(BUILD)/sdfdisplace render --out demo.png

# Installs, builds and runs every test (C++, Python, Blender).
test: deps-test
	$(MAKE) build
	ctest --test-dir $(BUILD) --output-on-failure -j 1

bench: deps
	$(MAKE) build
	$(BUILD)/sdfdisplace bench

clean:
	rm -rf $(BUILD)
