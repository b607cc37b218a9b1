# The front door. Every target first bootstraps the Debian packages it needs (quick when present).
# CMake presets do the real work: host (optimised + tests), host-asan, cortex-m7 (QEMU).
SHELL := /bin/bash
.SHELLFLAGS := -o pipefail -c
JOBS  ?= $(shell nproc)
OUT   ?= out
TRACK ?= host_sim/tracks/test/test-01-oval.json
PILOT ?= pid1

CONFIGURE = @mkdir -p build && cmake --preset $(1) -Wno-dev > build/$(1).configure.log 2>&1 \
              || { cat build/$(1).configure.log; exit 1; }
# Ninja's per-file progress lines are dropped; warnings and errors stay visible.
BUILD     = @cmake --build --preset $(1) -j $(JOBS) $(if $(2),--target $(2)) 2>&1 | { grep -vE '^\[[0-9]+/[0-9]+\] ' || true; }

.PHONY: help bootstrap build race test test-host test-asan test-arm firmware-arm bench clean

help:
	@echo "make race          fly a race with the firmware core (TRACK=..., PILOT=pid1|pid2)"
	@echo "make test          every test: host, host under ASan+UBSan, Cortex-M7 under QEMU"
	@echo "make test-host     host tests only (fast)"
	@echo "make test-asan     host tests under AddressSanitizer + UBSan"
	@echo "make test-arm      firmware core tests on an emulated Cortex-M7, and the link check"
	@echo "make firmware-arm  cross-build the firmware core for Cortex-M7"
	@echo "make bench         benchmarks (ns per firmware step, simulator real-time factors)"

bootstrap:
	@bash tools/bootstrap.sh

build: bootstrap
	$(call CONFIGURE,host)
	$(call BUILD,host)

race: build
	@build/host/tools/cfn race --track $(TRACK) --pilot $(PILOT) --out $(OUT)

test: test-host test-asan test-arm

test-host: build
	@ctest --preset host

test-asan: bootstrap
	$(call CONFIGURE,host-asan)
	$(call BUILD,host-asan)
	@ctest --preset host-asan

firmware-arm: bootstrap
	$(call CONFIGURE,cortex-m7)
	$(call BUILD,cortex-m7)

test-arm: firmware-arm
	@ctest --preset cortex-m7

bench: build
	@build/host/tools/cfn bench

clean:
	rm -rf build
