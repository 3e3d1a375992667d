# Thin wrapper over scripts/ and CMake (as neovim's Makefile is): the two commands of the README.
#   make demo   install dependencies, build, run the main job on the built-in head phantom
#   make test   install dependencies, build, run the whole ctest suite
#   make fuzz   libFuzzer targets of tests/fuzz (clang), each run FUZZ_SECONDS (default 600)
BUILD_DIR ?= build
BUILD_TYPE ?= Release
CMAKE_FLAGS ?=
JOBS ?= $(shell nproc)

FUZZ_DIR ?= build-fuzz
FUZZ_SECONDS ?= 600
FUZZ_JOBS ?= $(JOBS)
FUZZ_TARGETS ?=

.PHONY: all deps configure build demo test test-sanitize fuzz bench install clean

all: build

deps:
	bash scripts/install-deps.sh

configure: deps
	cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) $(CMAKE_FLAGS)

build: configure
	cmake --build $(BUILD_DIR) -j $(JOBS)

demo: build
	bash scripts/demo.sh $(BUILD_DIR)

test: build
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS) $(CTEST_FLAGS)

test-sanitize:
	$(MAKE) test BUILD_DIR=build-sanitize BUILD_TYPE=RelWithDebInfo CMAKE_FLAGS="-DVP_SANITIZE=ON -DVP_BUILD_BENCH=OFF" \
	  CTEST_FLAGS="-LE long $(CTEST_FLAGS)"

# The fuzz targets and the library under them built by clang with -fsanitize=fuzzer,address,undefined;
# scripts/fuzz.sh runs them (CI: FUZZ_SECONDS=20) and fails on any crash, leak, hang or huge allocation.
fuzz: deps
	cmake -S . -B $(FUZZ_DIR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang \
	  -DCMAKE_CXX_COMPILER=clang++ -DVP_FUZZ=ON -DVP_BUILD_BENCH=OFF
	cmake --build $(FUZZ_DIR) -j $(JOBS) --target vp_fuzz_targets
	bash scripts/fuzz.sh $(FUZZ_DIR) $(FUZZ_SECONDS) $(FUZZ_JOBS) $(FUZZ_TARGETS)

bench: build
	bash scripts/bench.sh $(BUILD_DIR)

install: build
	cmake --install $(BUILD_DIR)

clean:
	rm -rf $(BUILD_DIR)
