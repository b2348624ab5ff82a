# The two commands of the README: `make run` opens the tool suite, `make test` runs every test.
# Both install what is missing first, then configure and build.

BUILD_DIR ?= build
BUILD_TYPE ?= RelWithDebInfo
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=

.PHONY: all deps configure build run test test-tsan clean format

all: build

deps:
	@./third_party/install_deps.sh

$(BUILD_DIR)/CMakeCache.txt:
	cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) $(CMAKE_FLAGS)

configure: deps $(BUILD_DIR)/CMakeCache.txt

build: configure
	cmake --build $(BUILD_DIR) -j $(JOBS)

run: build
	@if [ -z "$${DISPLAY:-}" ] && [ -z "$${WAYLAND_DISPLAY:-}" ]; then \
	  echo "make run: no display. Open a desktop session, or run it under a virtual one:"; \
	  echo "  xvfb-run -a -s '-screen 0 1600x1000x24' $(BUILD_DIR)/app/facsimile --quit-after-frames 60 --screenshot suite.png"; \
	  echo "Batch rendering needs no display: $(BUILD_DIR)/app/facsimile render --help"; \
	  exit 1; \
	fi
	$(BUILD_DIR)/app/facsimile

test: build
	cd $(BUILD_DIR) && xvfb-run -a -s "-screen 0 1600x1000x24" ctest --output-on-failure -j $(JOBS)
	$(MAKE) test-tsan

# The stream tests (threads and sockets) once more under ThreadSanitizer, in a build of their own
# that compiles only what test_stream needs.
TSAN_DIR ?= build-tsan

$(TSAN_DIR)/CMakeCache.txt:
	cmake -S . -B $(TSAN_DIR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFACSIMILE_SANITIZE=thread

test-tsan: deps $(TSAN_DIR)/CMakeCache.txt
	cmake --build $(TSAN_DIR) --target test_stream -j $(JOBS)
	TSAN_OPTIONS="halt_on_error=1" $(TSAN_DIR)/tests/test_stream

format:
	find app engine ui tests -name '*.cpp' -o -name '*.hpp' | xargs clang-format -i

clean:
	rm -rf $(BUILD_DIR) $(TSAN_DIR)
