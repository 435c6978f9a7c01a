# Thin wrapper around CMake. `make` builds, `make test` installs what is missing, builds and runs
# every test, `make demo` installs, builds and runs the press cell. Executables land in build/bin/.
SHELL := /bin/bash
MAKEFLAGS += --no-print-directory
BUILD ?= build
JOBS  ?= $(shell nproc 2>/dev/null || echo 2)
WERROR := $(if $(CI),ON,OFF)

.PHONY: all build deps configure test test-realtime demo bench fuzz format clean pki

all: build

deps:
	@./.ci/install-deps

configure:
	@cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPRESS_WERROR=$(WERROR) >/dev/null

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

test: deps build
	@cd $(BUILD) && { ctest --output-on-failure -j $(JOBS) -LE realtime $(CTEST_ARGS) 2>&1 | tee ctest-output.txt; \
	  rc=$${PIPESTATUS[0]}; ../.ci/print-counts . ctest-output.txt; exit $$rc; }

# The fault scenarios with both processes on 1 kHz clocks (see tests/faults.cmake).
test-realtime: deps build
	@cd $(BUILD) && ctest --output-on-failure -L realtime $(CTEST_ARGS)

demo: deps build
	@./$(BUILD)/bin/press-cell --demo

bench: deps build
	@./$(BUILD)/bin/press-bench

fuzz: deps build
	@cmake --build $(BUILD) --target fuzz-long

# A test PKI for DDS Security: two CAs, the governance and the six roles (runtime, plant, bridge,
# operator, engineer, viewer), each in DIR/<role>; see config/security/make-pki.sh.
pki:
	@test -n "$(DIR)" || { echo "make pki DIR=folder" >&2; exit 2; }
	@./config/security/make-pki.sh "$(DIR)"

format:
	@clang-format -i $$(git ls-files '*.c' '*.h')

clean:
	@rm -rf $(BUILD)
