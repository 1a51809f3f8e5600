# spinroll: the two commands of the README, and a few more.
#   make demo   installs what is missing, builds, runs the paper scenarios, prints a table
#   make test   the same set-up, then every test
#   make bench  the benchmarks (bench/), including the end-to-end throughput run
#   make fuzz   the libFuzzer targets (fuzz/), FUZZ_SECONDS each (default 60)
#   With CI=true, make test also runs the whole suite under ASan + UBSan (build-asan/).
#   make check-format  fails when a tracked .hpp/.cpp file does not match .clang-format
#                      (part of make test)
#   make check-docs    fails when a reference to docs/formats.md or docs/model.md does not resolve
#   make firmware-test the Cortex-M4F firmware (build-m4/) under QEMU against the desktop
#                      (docs/firmware.md); part of make test when arm-none-eabi-gcc and
#                      qemu-system-arm are installed (scripts/setup installs them)

BUILD_DIR ?= build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
FUZZ_SECONDS ?= 60
FUZZ_TARGETS = csv_reader estimator estimator_config scenario import_map
CMAKE_FLAGS ?=

.PHONY: all setup configure build demo test bench fuzz format check-format check-docs clean install firmware firmware-test

all: build

setup:
	@./scripts/setup

$(BUILD_DIR)/CMakeCache.txt:
	@./scripts/setup
	cmake --preset release $(CMAKE_FLAGS)

configure: $(BUILD_DIR)/CMakeCache.txt

build: setup configure
	cmake --build $(BUILD_DIR) -j $(JOBS)

demo: build
	./scripts/demo

test: build
	ctest --test-dir $(BUILD_DIR) --output-on-failure -j $(JOBS)
	@if command -v arm-none-eabi-gcc >/dev/null 2>&1 && command -v qemu-system-arm >/dev/null 2>&1; then \
	  $(MAKE) --no-print-directory firmware-test; \
	else \
	  echo "make test: arm-none-eabi-gcc or qemu-system-arm missing (scripts/setup installs them): firmware-test not run"; \
	fi
	@$(MAKE) --no-print-directory check-format
	@if [ "$$CI" = "true" ]; then JOBS=$(JOBS) ./scripts/asan-test; fi

fuzz: setup
	cmake --preset fuzz
	cmake --build build-fuzz -j $(JOBS) --target $(addprefix fuzz_,$(FUZZ_TARGETS))
	./scripts/fuzz $(FUZZ_SECONDS) $(FUZZ_TARGETS)

# The firmware (firmware/, docs/firmware.md): the cross build for a Cortex-M4F in build-m4/.
build-m4/CMakeCache.txt:
	@./scripts/setup
	cmake --preset cortex-m4

firmware: build-m4/CMakeCache.txt
	cmake --build build-m4 -j $(JOBS)

# The QEMU estimate against the desktop's on the paper scenarios, the sizes, stack and
# instructions per call.
firmware-test: build firmware
	BUILD_DIR=$(BUILD_DIR) ./scripts/firmware-test

bench: build
	./scripts/bench

format:
	clang-format -i $$(git ls-files '*.hpp' '*.cpp')

# Checks only, changes nothing: every tracked C++ file against .clang-format.
check-format: setup
	clang-format --dry-run -Werror $$(git ls-files '*.hpp' '*.cpp')

# Every "docs/formats.md section N" and "docs/model.md eq. (N)" names a section or an
# equation that exists (the configuration keys: tests/test_estimator_keys.cpp).
check-docs:
	./scripts/check-doc-refs

install: build
	cmake --install $(BUILD_DIR)

clean:
	rm -rf $(BUILD_DIR) build-asan build-fuzz build-m4 out
