# Thin wrapper around CMake. `make demo` and `make test` are complete on a fresh Debian 12
# machine as root: they install missing packages, configure, build Release and run.
BUILD ?= build
JOBS ?= $(shell nproc)

.PHONY: all deps models configure build demo test bench format clean

all: build

deps:
	scripts/install-deps

configure: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

models: deps
	scripts/fetch-models

build: configure models
	cmake --build $(BUILD) -j$(JOBS)

demo: build
	$(BUILD)/bin/sg3d demo --out demo-out

test: build
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

bench: build
	scripts/run-benchmarks $(BUILD)

format:
	find src cli tests bench -name '*.cc' -o -name '*.h' | xargs clang-format -i

clean:
	rm -rf $(BUILD) demo-out
