# `make bench`: the generated C against numeric Pinocchio, CasADi's virtual machine,
# the Python reference and MuJoCo, per model; writes out/bench.json and docs/performance.md.
# Included by the main Makefile; uses its PY, VENV, SETUP_STAMP, CC, GEN_CFLAGS.
#
# Per model two harness executables, identical but for the build of the generated C they link:
#   build/bench/<model>/harness_shipped  build/<model>/lib<model>.a, as `make runtime` builds it
#                                        (GEN_CFLAGS)
#   build/bench/<model>/harness_tuned    the same C compiled with BENCH_GEN_CFLAGS
# Both link the runtime's build/<model>/libfbm_ctl.a (plant_rk4, ctl_step) unchanged.

BENCH_DIR := build/bench
BENCH_CXXFLAGS := -std=c++17 -O3 -DNDEBUG -Wall -Wno-unused-function
# The generated C as the bench compiles it (docs/performance.md, "Builds of the generated C"): the
# Makefile's bar (GEN_CFLAGS without -O2), the host's ISA (AVX-512's 32 registers cut the spills
# of these long straight-line functions), -ffp-contract=fast (FMA; ISO C mode turns contraction
# off) and -fno-math-errno (no errno branch after every sqrt). No fast-math: the runtime's guards
# need IEEE infinities and NaNs. Clang when installed (-Os: the code is fetch-bound, and clang's
# is 5-10 % faster on the dynamics than GCC's here), else $(CC) with -O3 and
# -fno-semantic-interposition (which lets GCC inline CasADi's casadi_sq despite -fPIC).
BENCH_GEN_CC := $(or $(shell command -v clang 2>/dev/null),$(CC))
ifeq ($(notdir $(BENCH_GEN_CC)),clang)
BENCH_GEN_OPT := -Os -march=native -ffp-contract=fast -fno-math-errno
else
BENCH_GEN_OPT := -O3 -march=native -ffp-contract=fast -fno-semantic-interposition -fno-math-errno
endif
BENCH_GEN_CFLAGS := $(filter-out -O2,$(GEN_CFLAGS)) $(BENCH_GEN_OPT)
BENCH_MUJOCO_VERSION := 4.0.1
BENCH_MUJOCO_STAMP := $(VENV)/.bench-mujoco
# Flags from the installed wheels (evaluated only when a bench recipe runs).
BENCH_PIN_CFLAGS = $(shell $(PY) bench/flags.py pinocchio-cflags)
BENCH_CASADI_CFLAGS = $(shell $(PY) bench/flags.py casadi-cflags)
BENCH_MUJOCO_CFLAGS = $(shell $(PY) bench/flags.py mujoco-cflags)
BENCH_LIBS = $(shell $(PY) bench/flags.py libs)
BENCH_REPEATS ?= 51
# The paper's two models: bench/run.py holds their reference loops and speed-up thresholds.
BENCH_MODELS := planar3 jemrms_sfa
BENCH_EXES := $(foreach m,$(BENCH_MODELS),$(BENCH_DIR)/$(m)/harness_shipped $(BENCH_DIR)/$(m)/harness_tuned)

.PHONY: bench bench-build bench-campaign

bench-build: $(BENCH_EXES)

# bench/run.py writes docs/performance.md whole; bench/campaign.py then replaces its own section
# ("Campaign throughput": SIL runs bare against the campaign engine on one and two local workers).
bench: bench-build runtime
	$(PY) bench/run.py --models $(BENCH_MODELS) --repeats $(BENCH_REPEATS) \
		--shipped-cflags "$(CC) $(GEN_CFLAGS)" --tuned-cflags "$(notdir $(BENCH_GEN_CC)) $(BENCH_GEN_CFLAGS)"
	$(PY) bench/campaign.py

bench-campaign: runtime
	$(PY) bench/campaign.py

# MuJoCo's C library and headers come in the mujoco-core wheel (PyPI); without it the bench runs
# and writes speedup_vs_mujoco_rk4 = null with the reason.
$(BENCH_MUJOCO_STAMP): | $(SETUP_STAMP)
	$(PY) -m pip install --quiet mujoco-core==$(BENCH_MUJOCO_VERSION) || \
		echo "== bench: mujoco-core $(BENCH_MUJOCO_VERSION) not installable; MuJoCo is left out"
	touch $@

$(BENCH_DIR)/vm.o: bench/vm.cpp bench/vm.hpp | $(SETUP_STAMP)
	@mkdir -p $(@D)
	$(CXX) $(BENCH_CXXFLAGS) $(BENCH_CASADI_CFLAGS) -c $< -o $@

$(BENCH_DIR)/mujoco_rk4.o: bench/mujoco_rk4.c bench/mujoco_rk4.h $(BENCH_MUJOCO_STAMP)
	@mkdir -p $(@D)
	$(CC) -std=c99 -O2 -Wall $(BENCH_MUJOCO_CFLAGS) -c $< -o $@

define bench_model_rules
$(BENCH_DIR)/$(1)/baseline.o: bench/baseline.cpp bench/baseline.hpp bench/config.hpp generated/$(1)/manifest.json | $(SETUP_STAMP)
	@mkdir -p $$(@D)
	@echo "== bench: compiling the Pinocchio baseline for $(1) (about a minute)"
	$(CXX) $(BENCH_CXXFLAGS) $$(BENCH_PIN_CFLAGS) -DFBM_MODEL_HEADER='"$(1)_model.h"' -Igenerated/$(1) \
		-Iruntime_c -c $$< -o $$@

$(BENCH_DIR)/$(1)/harness.o: bench/harness.cpp bench/baseline.hpp bench/config.hpp bench/vm.hpp bench/mujoco_rk4.h \
		generated/$(1)/manifest.json $(RUNTIME_HEADERS) $(BENCH_MUJOCO_STAMP)
	@mkdir -p $$(@D)
	$(CXX) $(BENCH_CXXFLAGS) $$(BENCH_MUJOCO_CFLAGS) -DFBM_MODEL_HEADER='"$(1)_model.h"' -Igenerated/$(1) \
		-Iruntime_c -c $$< -o $$@

$(BENCH_DIR)/$(1)/tuned/$(1).o: generated/$(1)/manifest.json mk/bench.mk
	@mkdir -p $$(@D)
	$(BENCH_GEN_CC) $(BENCH_GEN_CFLAGS) -c generated/$(1)/$(1).c -o $$@

$(BENCH_DIR)/$(1)/tuned/lib$(1).a: $(BENCH_DIR)/$(1)/tuned/$(1).o
	rm -f $$@ && ar rcs $$@ $$<

$(BENCH_DIR)/$(1)/harness_shipped: $(BENCH_DIR)/$(1)/harness.o $(BENCH_DIR)/$(1)/baseline.o $(BENCH_DIR)/vm.o \
		$(BENCH_DIR)/mujoco_rk4.o build/$(1)/libfbm_ctl.a build/$(1)/lib$(1).a
	$(CXX) $$^ -o $$@ $$(BENCH_LIBS)

$(BENCH_DIR)/$(1)/harness_tuned: $(BENCH_DIR)/$(1)/harness.o $(BENCH_DIR)/$(1)/baseline.o $(BENCH_DIR)/vm.o \
		$(BENCH_DIR)/mujoco_rk4.o build/$(1)/libfbm_ctl.a $(BENCH_DIR)/$(1)/tuned/lib$(1).a
	$(CXX) $$^ -o $$@ $$(BENCH_LIBS)
endef
$(foreach m,$(BENCH_MODELS),$(eval $(call bench_model_rules,$(m))))
