# The two commands of the README: `make run` opens the tool suite, `make test` runs every test.
# Both install what is missing first, then configure and build.

# Release (-O3): the build users get, with the tests, so `make test` runs every test on the
# optimised program and `make package` packs the same build. For a debugger:
# `make BUILD_DIR=build-debug BUILD_TYPE=RelWithDebInfo` (or Debug).
BUILD_DIR ?= build
BUILD_TYPE ?= Release
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=
# The team's builds treat warnings as errors; a plain `cmake` configure (a user's, a packager's)
# does not (CMakeLists.txt). Each build folder is configured again when this Makefile changes.
TEAM_FLAGS = -DFACSIMILE_WERROR=ON
# Ninja starts a target's compiles while the libraries it links are still being built (Make's
# generated files wait for them), which keeps both cores busy with one unity batch per target
# (cmake/compile_time.cmake). A build folder made with another generator is configured afresh.
GENERATOR ?= Ninja
define configure_build_dir
	@if [ -f $(1)/CMakeCache.txt ] && ! grep -qx 'CMAKE_GENERATOR:INTERNAL=$(GENERATOR)' $(1)/CMakeCache.txt; then \
	  echo "$(1): made with another generator; configuring it afresh for $(GENERATOR)"; \
	  rm -rf $(1)/CMakeCache.txt $(1)/CMakeFiles; \
	fi
	cmake -G "$(GENERATOR)" -S . -B $(1) $(2)
	@touch $(1)/CMakeCache.txt
endef

.PHONY: all deps configure build run test test-normal test-asan build-asan run-asan test-tsan build-tsan \
	run-tsan package fuzz fidelity images clean format

all: build

deps:
	@echo "deps: start at $$(date +%T)"
	@./third_party/install_deps.sh

$(BUILD_DIR)/CMakeCache.txt: Makefile
	$(call configure_build_dir,$(BUILD_DIR),-DCMAKE_BUILD_TYPE=$(BUILD_TYPE) $(TEAM_FLAGS) $(CMAKE_FLAGS))

configure: deps $(BUILD_DIR)/CMakeCache.txt

build: configure
	@echo "build: starts at $$(date +%T)"
	cmake --build $(BUILD_DIR) -j $(JOBS)

run: build
	@if [ -z "$${DISPLAY:-}" ] && [ -z "$${WAYLAND_DISPLAY:-}" ]; then \
	  echo "make run: no display. Open a desktop session, or run it under a virtual one:"; \
	  echo "  xvfb-run -a -s '-screen 0 1600x1000x24' $(BUILD_DIR)/app/facsimile --quit-after-frames 60 --screenshot suite.png"; \
	  echo "Batch rendering needs no display: $(BUILD_DIR)/app/facsimile render --help"; \
	  exit 1; \
	fi
	$(BUILD_DIR)/app/facsimile

# `make test`: the normal tests, the .deb, then every test again under ASan+UBSan and the
# threaded ones under TSan (docs/reliability.md "Sanitizers and CI time"). A stage that runs tests
# leaves a core idle much of the time (paced streams, sockets, timeouts), so the next sanitizer
# build compiles beside it at nice 19, its output held back until it ends (tools/test_stages.sh).
# Each stage prints when it starts and ends, so a CI log shows where the time goes.
test: build
	@MAKE="$(MAKE)" tools/test_stages.sh "$(ASAN_DIR)" "$(TSAN_DIR)"

# The normal tests alone, on the build that `make build` made.
test-normal: build
	cd $(BUILD_DIR) && xvfb-run -a -s "-screen 0 1600x1000x24" ctest --output-on-failure -j $(JOBS)

# Every test once more under AddressSanitizer, LeakSanitizer and UndefinedBehaviorSanitizer, in a
# build of its own (docs/reliability.md). Any report fails the test; leak suppressions, each with
# its reason, are in tests/sanitizers/lsan.supp. The OpenGL tests (label gl) append
# detect_leaks=0 to ASAN_OPTIONS themselves (tests/CMakeLists.txt), so one ctest runs them all.
ASAN_DIR ?= build-asan
SANITIZER_ENV = ASAN_OPTIONS=detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1 \
	LSAN_OPTIONS=suppressions=$(CURDIR)/tests/sanitizers/lsan.supp:print_suppressions=0 \
	UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1

$(ASAN_DIR)/CMakeCache.txt: Makefile
	$(call configure_build_dir,$(ASAN_DIR),-DCMAKE_BUILD_TYPE=RelWithDebInfo -DFACSIMILE_SANITIZE=address $(TEAM_FLAGS))

test-asan: build-asan
	$(MAKE) --no-print-directory run-asan

build-asan: deps $(ASAN_DIR)/CMakeCache.txt
	cmake --build $(ASAN_DIR) -j $(JOBS)

run-asan:
	cd $(ASAN_DIR) && $(SANITIZER_ENV) xvfb-run -a -s "-screen 0 1600x1000x24" \
	  ctest --output-on-failure -j $(JOBS)

# The stream tests (threads and sockets) and the suite's tests with a network session (the
# Network panel and the stream session, tests/ui/test_panel_network.cpp) once more under
# ThreadSanitizer, in a build of their own that compiles only what those tests need.
TSAN_DIR ?= build-tsan

$(TSAN_DIR)/CMakeCache.txt: Makefile
	$(call configure_build_dir,$(TSAN_DIR),-DCMAKE_BUILD_TYPE=RelWithDebInfo -DFACSIMILE_SANITIZE=thread $(TEAM_FLAGS))

# Most of test_stream's time is waiting (paced streams, timeouts), so it runs as two processes at
# once: the files named in TSAN_SECOND_SHARD, and every other file (exclusion: a new test file is
# never left out). Both must pass.
TSAN_ENV = TSAN_OPTIONS="halt_on_error=1 suppressions=$(CURDIR)/tests/sanitizers/tsan.supp"
TSAN_SECOND_SHARD = *test_faults.cpp,*test_extension_network.cpp,*test_network.cpp

test-tsan: build-tsan
	$(MAKE) --no-print-directory run-tsan

build-tsan: deps $(TSAN_DIR)/CMakeCache.txt
	cmake --build $(TSAN_DIR) --target test_stream test_ui_network -j $(JOBS)

run-tsan:
	$(TSAN_ENV) $(TSAN_DIR)/tests/test_stream --source-file='$(TSAN_SECOND_SHARD)' & second=$$!; \
	  $(TSAN_ENV) $(TSAN_DIR)/tests/test_stream --source-file-exclude='$(TSAN_SECOND_SHARD)'; first=$$?; \
	  wait $$second; second=$$?; \
	  echo "test-tsan: test_stream shards exited $$first and $$second"; \
	  test $$first -eq 0 && test $$second -eq 0
	$(TSAN_ENV) $(TSAN_DIR)/tests/test_ui_network

# The .deb (CPack, cmake/install.cmake) from the normal build: Release, warnings as errors, so an
# -O3-only warning cannot come back unseen (the install rules pack the program, its data and docs,
# never the tests). Install it with `apt-get install ./$(BUILD_DIR)/facsimile_VERSION_amd64.deb`.
package: build
	cd $(BUILD_DIR) && cpack -G DEB
	@ls $(BUILD_DIR)/facsimile_*.deb

# libFuzzer (clang) over every parser and loader, FUZZ_SECONDS seconds each, in its own build.
FUZZ_DIR ?= build-fuzz
FUZZ_SECONDS ?= 60

$(FUZZ_DIR)/CMakeCache.txt:
	cmake -S tests/fuzz -B $(FUZZ_DIR) -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=RelWithDebInfo

fuzz: deps $(FUZZ_DIR)/CMakeCache.txt
	cmake --build $(FUZZ_DIR) -j $(JOBS)
	tests/fuzz/run.sh $(FUZZ_DIR) $(FUZZ_SECONDS)

# Issue #11's measurement: what a classifier of real faces (face-api.js, npm packages installed
# into $(BUILD_DIR)/fidelity) reads in the renders; writes docs/fidelity.md. Not part of `make test`.
fidelity: build
	BUILD_DIR=$(BUILD_DIR) tools/fidelity/run.sh

# The README's pictures in docs/images, made again from this build (renders need no display; the
# suite's screenshots use xvfb-run).
images: build
	tools/readme_images.sh $(BUILD_DIR)

format:
	find app engine ui tests -name '*.cpp' -o -name '*.hpp' | xargs clang-format -i

clean:
	rm -rf $(BUILD_DIR) $(TSAN_DIR) $(ASAN_DIR) $(FUZZ_DIR)
