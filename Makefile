# incline — entry points. `make demo` and `make test` set up a fresh Debian machine (deps),
# build, and run. Build trees: build/ (default, RelWithDebInfo, -Werror), build-asan/,
# build-tsan/, build-clang/, build-bench/ (Release).

JOBS      ?= $(shell nproc)
CMAKE     ?= cmake
LAUNCHER  := $(shell command -v ccache >/dev/null 2>&1 && echo -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
CONFIGURE  = $(CMAKE) -S . -G "Unix Makefiles" $(LAUNCHER) -DINCLINE_WERROR=ON
CTEST_ARGS ?= --output-on-failure -j $(JOBS)

.PHONY: all deps configure build test test-asan test-tsan test-clang bench cyclictest demo format format-check tidy install clean cross-aarch64

all: build

deps:
	@./toolchain/deps.sh

# Configuring every time is cheap and picks up new module folders.
configure: deps
	$(CONFIGURE) -B build -DCMAKE_TOOLCHAIN_FILE=toolchain/gcc.cmake -DCMAKE_BUILD_TYPE=RelWithDebInfo > /dev/null

build: configure
	$(CMAKE) --build build -j $(JOBS)

test: build
	cd build && ctest $(CTEST_ARGS)

test-asan: deps
	$(CONFIGURE) -B build-asan -DCMAKE_TOOLCHAIN_FILE=toolchain/clang.cmake -DCMAKE_BUILD_TYPE=Debug \
	  -DCMAKE_CXX_FLAGS_DEBUG="-g -O1" -DINCLINE_SANITIZE="address;undefined" -DINCLINE_BUILD_BENCH=OFF
	$(CMAKE) --build build-asan -j $(JOBS)
	cd build-asan && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
	  LSAN_OPTIONS=suppressions=$(CURDIR)/toolchain/lsan.supp \
	  ctest $(CTEST_ARGS) -LE slow

test-tsan: deps
	$(CONFIGURE) -B build-tsan -DCMAKE_TOOLCHAIN_FILE=toolchain/clang.cmake -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DINCLINE_SANITIZE=thread -DINCLINE_BUILD_BENCH=OFF
	$(CMAKE) --build build-tsan -j $(JOBS)
	cd build-tsan && TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" ctest $(CTEST_ARGS) -LE slow

test-clang: deps
	$(CONFIGURE) -B build-clang -DCMAKE_TOOLCHAIN_FILE=toolchain/clang.cmake -DINCLINE_BUILD_BENCH=OFF
	$(CMAKE) --build build-clang -j $(JOBS)
	cd build-clang && ctest $(CTEST_ARGS)

bench: deps
	$(CONFIGURE) -B build-bench -DCMAKE_TOOLCHAIN_FILE=toolchain/gcc.cmake -DCMAKE_BUILD_TYPE=Release
	$(CMAKE) --build build-bench -j $(JOBS) --target benches incline
	./build-bench/bench/run_all.sh

# Just the control-loop vs cyclictest comparison (part of `make bench`). RT_BENCH_SECONDS,
# RT_BENCH_PERIOD_US, RT_BENCH_PRIORITY, RT_BENCH_CPU, RT_BENCH_LOAD override its defaults.
cyclictest: deps
	$(CONFIGURE) -B build-bench -DCMAKE_TOOLCHAIN_FILE=toolchain/gcc.cmake -DCMAKE_BUILD_TYPE=Release
	$(CMAKE) --build build-bench -j $(JOBS) --target incline
	./tests/bench/rt_cyclictest_compare.sh build-bench

# The café in loopback mode: mapping tour, traversable map, the five navigation tasks;
# out/demo/report.md, the JSON reports and the pictures.
# The demo needs only the binary: build just that target (a fresh machine need not compile the
# tests and benches first).
demo: configure
	$(CMAKE) --build build -j $(JOBS) --target incline
	./build/incline demo --out out/demo

cross-aarch64: deps
	$(CONFIGURE) -B build-aarch64 -DCMAKE_TOOLCHAIN_FILE=toolchain/aarch64-linux-gnu.cmake \
	  -DINCLINE_BUILD_TESTS=OFF -DINCLINE_BUILD_BENCH=OFF
	$(CMAKE) --build build-aarch64 -j $(JOBS)

SOURCES = $(shell git ls-files '*.h' '*.cpp' 2>/dev/null)
format:
	clang-format -i $(SOURCES)
format-check:
	clang-format --dry-run --Werror $(SOURCES)
tidy: configure
	clang-tidy -p build --quiet $(filter %.cpp,$(SOURCES))

install: build
	$(CMAKE) --install build

clean:
	rm -rf build build-asan build-tsan build-clang build-bench build-aarch64
