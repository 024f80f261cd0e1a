# rgbdcal: the README's two commands are `make demo` and `make test`. Each installs what is missing.
BUILD_DIR      ?= build
ASAN_DIR       ?= build-asan
FUZZ_DIR       ?= build-fuzz
TSAN_DIR       ?= build-tsan
JOBS           ?= $(shell nproc)
CMAKE_FLAGS    ?=
FUZZ_SECONDS   ?= 60
BENCH_ARGS     ?=
CTEST_ARGS     ?=
CXX_SOURCES     = $(shell git ls-files --cached --others --exclude-standard '*.h' '*.cc')

.PHONY: all deps configure build demo test browser-test bench fuzz tsan format format-check sanitize clean

all: build

deps:
	@bash scripts/install-deps.sh

configure: deps
	cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=Release $(CMAKE_FLAGS)

build: configure
	cmake --build $(BUILD_DIR) -j $(JOBS)

# The README's first command: simulate the paper's cell, evaluate every method, compare with the paper.
DEMO_ARGS      ?=
demo: build
	$(BUILD_DIR)/bin/rgbdcal demo --out demo $(DEMO_ARGS)

test: build
	cd $(BUILD_DIR) && ctest --output-on-failure --timeout 900 -j $(JOBS) $(CTEST_ARGS)

# The HTML report in headless Chromium (the demo's report.html from disk: no script errors, the
# tables, a screenshot of the charts and the 3-D canvas) and the exports through Open3D's and
# OpenCV's readers: the tests labelled "browser" (`make test` runs them too).
browser-test: build
	cd $(BUILD_DIR) && ctest --output-on-failure --timeout 900 -L browser $(CTEST_ARGS)

bench: build
	$(BUILD_DIR)/bin/rgbdcal_bench $(BENCH_ARGS)

# AddressSanitizer + UndefinedBehaviorSanitizer build; builds and runs the unit tests only
# (SANITIZE_LABELS=. builds everything and runs the end-to-end tests too; the studies are labelled
# `study`, not `unit`).
# Line tables only (-g1): the sanitizers' stack traces keep file and line, the build is faster.
# -O2, not the -O1 the sanitizers' manuals name as the least: the unit tests' Eigen-heavy pixel
# loops run 1.5-1.9x faster (571 -> 401 s for all of them under clang), the tree compiles ~30 %
# slower (870 -> 1140 CPU-s); from a cold tree a small net gain (1006 -> 978 s).
# SANITIZE_CXX=clang++ builds with clang; with SANITIZE_FUZZ=ON the same tree also holds the
# libFuzzer targets (`scripts/run-fuzzers.sh $(ASAN_DIR)/bin 20`), with the coverage
# instrumentation on the parsers' sources only, so the tests run at full speed. CI does this.
SANITIZE_LABELS ?= unit
SANITIZE_CXX    ?= g++
SANITIZE_FUZZ   ?= OFF
# With the default labels only the unit tests' executables (and the fuzzers) are built.
SANITIZE_TARGETS ?= $(if $(filter unit,$(SANITIZE_LABELS)),rgbdcal_unit_tests \
                    $(if $(filter ON,$(SANITIZE_FUZZ)),rgbdcal_fuzzers),all)
sanitize: deps
	cmake -S . -B $(ASAN_DIR) -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS=-O2 -DCMAKE_CXX_FLAGS_DEBUG=-g1 \
	  -DCMAKE_CXX_COMPILER=$(SANITIZE_CXX) -DRGBDCAL_FUZZ=$(SANITIZE_FUZZ) \
	  -DRGBDCAL_SANITIZE=address,undefined -DRGBDCAL_BUILD_BENCHMARKS=OFF $(CMAKE_FLAGS)
	cmake --build $(ASAN_DIR) -j $(JOBS) --target $(SANITIZE_TARGETS)
	cd $(ASAN_DIR) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 \
	  ctest --output-on-failure --timeout 1800 -j $(JOBS) -L '$(SANITIZE_LABELS)' $(CTEST_ARGS)

# Each libFuzzer target (clang, AddressSanitizer + UndefinedBehaviorSanitizer) for FUZZ_SECONDS
# (60 s by default), FUZZ_JOBS at a time (default 1; each target has a core of its own), seeded by
# the seed tool (fuzz/make_seeds.cc). Builds only the fuzzers, the seed tool and the libraries they
# link; line tables only (-g1), as for `make sanitize`. The fuzzers of a clang sanitizer tree with
# the tests (`make sanitize SANITIZE_CXX=clang++ SANITIZE_FUZZ=ON`) run without this target:
# `FUZZ_JOBS=2 scripts/run-fuzzers.sh $(ASAN_DIR)/bin 20`.
FUZZ_JOBS      ?= 1
fuzz: deps
	cmake -S . -B $(FUZZ_DIR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
	  '-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG' \
	  -DRGBDCAL_FUZZ=ON -DRGBDCAL_SANITIZE=address,undefined \
	  -DRGBDCAL_BUILD_TESTS=OFF -DRGBDCAL_BUILD_BENCHMARKS=OFF $(CMAKE_FLAGS)
	cmake --build $(FUZZ_DIR) -j $(JOBS) --target rgbdcal_fuzzers
	@FUZZ_JOBS=$(FUZZ_JOBS) bash scripts/run-fuzzers.sh $(FUZZ_DIR)/bin $(FUZZ_SECONDS)

# ThreadSanitizer build of the parallel code's tests only, then runs them (not the studies): the
# thread pool, progress reporting, and the pipeline (simulate, evaluate, fuse, hand-eye over views
# in parallel, one thread against two) on tiny datasets (pipeline/threads_test, which runs
# OpenCV's own loops sequentially: ThreadSanitizer cannot see their synchronisation, and checking
# and suppressing the false races it reports there cost several times the test's own work). The
# pipeline's larger tests take over 20 min under ThreadSanitizer; name them to run them too, e.g.
# `make tsan TSAN_TESTS="pipeline/evaluate_test pipeline/fuse_test pipeline/hand_eye_dataset_test"`.
TSAN_TESTS     ?= util/parallel_test util/progress_test pipeline/threads_test
empty          :=
space          := $(empty) $(empty)
tsan: deps
	cmake -S . -B $(TSAN_DIR) -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS=-O2 -DCMAKE_CXX_FLAGS_DEBUG=-g1 \
	  -DRGBDCAL_SANITIZE=thread -DRGBDCAL_BUILD_BENCHMARKS=OFF $(CMAKE_FLAGS)
	cmake --build $(TSAN_DIR) -j $(JOBS) --target $(subst /,_,$(TSAN_TESTS))
	cd $(TSAN_DIR) && TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$(CURDIR)/scripts/tsan.supp" \
	  ctest --output-on-failure --timeout 1800 -j $(JOBS) -LE study \
	  -R '^($(subst $(space),|,$(strip $(TSAN_TESTS))))$$' $(CTEST_ARGS)

format:
	clang-format -i $(CXX_SOURCES)

format-check:
	@clang-format --dry-run --Werror $(CXX_SOURCES) && echo "format-check: clean"

clean:
	rm -rf $(BUILD_DIR) $(ASAN_DIR) $(FUZZ_DIR) $(TSAN_DIR)
