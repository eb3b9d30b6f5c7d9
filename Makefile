# galvaplan: the two commands from nothing.
#   make demo   install dependencies if missing, configure, build, run the main job
#   make test   the same, then every test suite (ctest, output on failure)
# Other targets: make build, make bench, make sanitize, make fuzz, make format, make clean.

BUILD_DIR ?= build
BUILD_TYPE ?= Release
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
# CI sets CI=true: warnings become errors there.
ifeq ($(CI),true)
  WERROR ?= ON
else
  WERROR ?= OFF
endif
CMAKE_FLAGS ?=

GALVAPLAN := $(BUILD_DIR)/cli/galvaplan
DEMO_DIR := $(BUILD_DIR)/demo

.PHONY: deps configure build demo test bench format clean sanitize fuzz

deps:
	@scripts/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) -DGALVAPLAN_WERROR=$(WERROR) \
	  $(CMAKE_FLAGS) > $(BUILD_DIR).configure.log 2>&1 || (cat $(BUILD_DIR).configure.log; exit 1)

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

# The main job: plan the 5-waypoint zigzag (minimum time) with the default method, verify it on
# the full model, and show the brief report and where the schedule and the plot are.
demo: build
	@rm -rf $(DEMO_DIR)
	$(GALVAPLAN) plan examples/scenarios/zigzag5.yaml --out $(DEMO_DIR)
	$(GALVAPLAN) verify examples/scenarios/zigzag5.yaml --schedule $(DEMO_DIR)/schedule.csv

test: build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

bench: build
	@for b in $(BUILD_DIR)/bench/*_bench; do $$b; done

# The whole test suite under AddressSanitizer and UndefinedBehaviorSanitizer (gcc), in its own
# build directory.
SANITIZE_DIR ?= build-sanitize
sanitize: deps
	@cmake -S . -B $(SANITIZE_DIR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGALVAPLAN_WERROR=$(WERROR) \
	  -DGALVAPLAN_SANITIZE=address,undefined -DGALVAPLAN_BUILD_BENCHMARKS=OFF > $(SANITIZE_DIR).configure.log 2>&1 \
	  || (cat $(SANITIZE_DIR).configure.log; exit 1)
	@cmake --build $(SANITIZE_DIR) -j $(JOBS)
	@cd $(SANITIZE_DIR) && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 \
	  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 ctest --output-on-failure -j $(JOBS)

# libFuzzer on the scenario and schedule readers (clang), FUZZ_SECONDS each (not in make test).
# Corpora start from the examples; crashes land in build-fuzz/crashes/.
FUZZ_DIR ?= build-fuzz
FUZZ_SECONDS ?= 60
fuzz: deps
	@cmake -S . -B $(FUZZ_DIR) -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
	  -DGALVAPLAN_FUZZ=ON -DGALVAPLAN_BUILD_TESTS=OFF -DGALVAPLAN_BUILD_BENCHMARKS=OFF \
	  > $(FUZZ_DIR).configure.log 2>&1 || (cat $(FUZZ_DIR).configure.log; exit 1)
	@cmake --build $(FUZZ_DIR) -j $(JOBS) --target scenario_fuzzer schedule_fuzzer
	@mkdir -p $(FUZZ_DIR)/corpus/scenario $(FUZZ_DIR)/corpus/schedule $(FUZZ_DIR)/crashes
	@cp examples/scenarios/*.yaml $(FUZZ_DIR)/corpus/scenario/
	@cp examples/schedules/*.csv $(FUZZ_DIR)/corpus/schedule/
	$(FUZZ_DIR)/tests/fuzz/scenario_fuzzer -max_total_time=$(FUZZ_SECONDS) -max_len=4096 \
	  -artifact_prefix=$(FUZZ_DIR)/crashes/ $(FUZZ_DIR)/corpus/scenario
	$(FUZZ_DIR)/tests/fuzz/schedule_fuzzer -max_total_time=$(FUZZ_SECONDS) -max_len=4096 \
	  -artifact_prefix=$(FUZZ_DIR)/crashes/ $(FUZZ_DIR)/corpus/schedule

format:
	@git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

clean:
	rm -rf $(BUILD_DIR) $(BUILD_DIR).configure.log $(SANITIZE_DIR) $(SANITIZE_DIR).configure.log \
	  $(FUZZ_DIR) $(FUZZ_DIR).configure.log
