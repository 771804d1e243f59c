# Forager: the two commands a newcomer needs are `make demo` and `make test`.
# Both install the missing Debian packages first (apt-get, as root), then
# configure and build the release preset in build/release.

BUILD_DIR := build/release
DATA_DIR  ?= $(abspath $(CURDIR)/../shared/data)
JOBS      ?= $(shell nproc)
RUN_DIR   ?= runs/demo
# Extra `forager run` options for the demo, e.g. DEMO_ARGS="--world tiny --no-cameras"
DEMO_ARGS ?=
FORAGER   := $(BUILD_DIR)/mission/forager

.PHONY: demo test bench asan fuzz setup configure build clean help

## demo: set up, build forager, and run the default simulated mission; prints where its outputs are
# Only the executable: the test binaries are make test's to build.
demo: configure
	cmake --build --preset release --target forager -j $(JOBS)
	$(FORAGER) run --hal sim --config config/rover.yaml --out $(RUN_DIR) $(DEMO_ARGS)

## test: set up, build, and run the whole test suite (not the benchmarks) through ctest
test: build
	ctest --preset release -j $(JOBS)

## bench: run the benchmarks (ctest label bench); JSON lands in build/release/bench/
bench: build
	mkdir -p $(BUILD_DIR)/bench
	ctest --preset bench -j 1

## asan: build and test with address + undefined-behaviour sanitizers (build/asan)
asan: setup
	cmake --preset asan -DFORAGER_DATA_DIR=$(DATA_DIR)
	cmake --build --preset asan -j $(JOBS)
	ctest --preset asan -j $(JOBS)

## fuzz: build the libFuzzer targets with clang (build/fuzz) and run each for FUZZ_SECONDS
FUZZ_SECONDS ?= 60
# Only `make fuzz` needs clang and its fuzzer runtime (libclang-rt, a mere
# recommendation of clang), so they are not in scripts/debian-packages.txt.
FUZZ_PACKAGES := clang libclang-rt-14-dev
fuzz: setup
	@dpkg-query -W -f='$${Status}\n' $(FUZZ_PACKAGES) 2>/dev/null \
	    | grep -c '^install ok installed$$' | grep -qx $(words $(FUZZ_PACKAGES)) \
	  || { sudo=$$([ "$$(id -u)" -eq 0 ] || echo sudo); $$sudo apt-get update -q \
	       && DEBIAN_FRONTEND=noninteractive $$sudo apt-get install -y -q \
	          --no-install-recommends $(FUZZ_PACKAGES); }
	cmake --preset fuzz -DFORAGER_DATA_DIR=$(DATA_DIR)
	cmake --build --preset fuzz -j $(JOBS)
	bash scripts/run-fuzzers.sh build/fuzz tests/fuzz/corpus $(FUZZ_SECONDS) $(DATA_DIR)

setup:
	bash scripts/setup-debian.sh

configure: setup
	cmake --preset release -DFORAGER_DATA_DIR=$(DATA_DIR)

build: configure
	cmake --build --preset release -j $(JOBS)

clean:
	rm -rf build

help:
	@grep -E '^## ' Makefile | sed 's/^## /  make /'

.PHONY: package cross-aarch64

## package: build forager and pack the Debian package (build/release/package/forager_<version>_<arch>.deb)
package: configure
	cmake --build $(BUILD_DIR) --target forager -j $(JOBS)
	cpack --config $(BUILD_DIR)/CPackConfig.cmake -G DEB

## cross-aarch64: set up Debian 12 arm64 multiarch and cross-build build/aarch64/mission/forager (slow)
cross-aarch64:
	JOBS=$(JOBS) bash scripts/cross-aarch64.sh build/aarch64
