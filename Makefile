# galvaplan: the two commands from nothing.
#   make demo   install dependencies if missing, configure, build, run the main job
#   make test   the same, then every test suite (ctest, output on failure)
# Other targets: make build, make bench, make format, make clean.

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

.PHONY: deps configure build demo test bench format clean

deps:
	@scripts/install-deps.sh

configure: deps
	@cmake -S . -B $(BUILD_DIR) -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) -DGALVAPLAN_WERROR=$(WERROR) \
	  $(CMAKE_FLAGS) > $(BUILD_DIR).configure.log 2>&1 || (cat $(BUILD_DIR).configure.log; exit 1)

build: configure
	@cmake --build $(BUILD_DIR) -j $(JOBS)

# The main job (for now): the torque/propulsion/potential profile of Figs. 5-6 at 5 V/cm.
demo: build
	@mkdir -p $(DEMO_DIR)
	$(GALVAPLAN) profile --field-V-per-cm 5 --out $(DEMO_DIR)/profile.csv
	@echo "First rows (phi_deg, torque_Nm, propulsion_N, potential_J):"
	@awk -F, 'NR == 1 || $$1 == -90 || $$1 == 0 || $$1 == 90 || $$1 == 180' $(DEMO_DIR)/profile.csv

test: build
	@cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

bench: build
	@for b in $(BUILD_DIR)/bench/*_bench; do $$b; done

format:
	@git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

clean:
	rm -rf $(BUILD_DIR) $(BUILD_DIR).configure.log
