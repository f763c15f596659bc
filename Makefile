# Thin wrapper around CMake. `make demo` and `make test` are complete on a fresh Debian 12
# machine as root: they install missing packages, configure, build Release and run.
BUILD ?= build
JOBS ?= $(shell nproc)

FUZZ ?= build-fuzz
FUZZ_SECONDS ?= 300

.PHONY: all deps models configure build demo test bench format clean fuzz-build fuzz fuzz-check

all: build

deps:
	scripts/install-deps

configure: deps
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release

models: deps
	scripts/fetch-models
	scripts/fetch-web
	scripts/fetch-tfjs

build: configure models
	cmake --build $(BUILD) -j$(JOBS)

demo: build
	$(BUILD)/bin/sg3d demo --out demo-out

test: build
	cd $(BUILD) && ctest --output-on-failure -j$(JOBS)

# Fuzz targets (tests/fuzz): `make fuzz` runs each for FUZZ_SECONDS; `make fuzz-check` (CI)
# runs each for 20 s from its seed corpus. A crash or sanitizer report fails the run.
fuzz-build: deps
	cmake -S . -B $(FUZZ) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSG3D_FUZZ=ON \
	  -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang > /dev/null
	cmake --build $(FUZZ) -j$(JOBS) --target fuzz_targets

fuzz: fuzz-build
	scripts/run-fuzz $(FUZZ) $(FUZZ_SECONDS)

fuzz-check: fuzz-build
	scripts/run-fuzz $(FUZZ) 20

bench: build
	scripts/run-benchmarks $(BUILD)

format:
	find src cli tests bench -name '*.cc' -o -name '*.h' | xargs clang-format -i

clean:
	rm -rf $(BUILD) $(FUZZ) demo-out
