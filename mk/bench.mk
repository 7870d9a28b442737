# `make bench`: the generated C against CasADi's plain code generation of the same algorithms and
# an expert Pinocchio baseline, each pair compiled with the same compiler and the same flags, per
# model and build; writes out/bench.json and docs/performance.md (bench/run.py).
# Included by the main Makefile; uses its PY, VENV, SETUP_STAMP, BRIDGE, GEN_SOURCES, CC,
# GEN_CFLAGS, RUNTIME_HEADERS.
#
# Per model one harness executable per build (bench/harness.cpp), identical but for the build
# of the three columns it links (bench/columns.hpp):
#   build/bench/<model>/harness_generic  the shipped build: the generated C is build/<model>/
#       lib<model>.a as `make runtime` builds it ($(CC), GEN_CFLAGS: -O2, generic x86-64); the
#       plain C and the expert baseline with the same compiler family and -O2
#   build/bench/<model>/harness_tuned    the three compiled by BENCH_TUNED_CC / _CXX with
#       BENCH_TUNED_OPT (the host's ISA)
# Both link the runtime's build/<model>/libfbm_ctl.a (ctl_step and plant_rk4 of the closed loop)
# unchanged.

BENCH_DIR := build/bench
BENCH_BUILDS := generic tuned
# The harness itself (timing, checks, JSON): not what is timed.
BENCH_CXXFLAGS := -std=c++17 -O2 -DNDEBUG -Wall -Wno-unused-function
# The columns' C++ (the expert baseline, the calls of the generated and plain C) and C, without
# the optimisation flags of the build.
BENCH_COLUMN_CXXFLAGS := -std=c++17 -DNDEBUG -Wall -Wno-unused-function
BENCH_COLUMN_CFLAGS := $(filter-out -O2,$(GEN_CFLAGS))
BENCH_GENERIC_CC := $(CC)
BENCH_GENERIC_CXX := $(CXX)
BENCH_GENERIC_OPT := -O2
# Tuned (bench/notes.md, "What is compared"): the host's ISA (AVX-512's 32 registers cut the spills
# of the generated straight-line functions), -ffp-contract=fast (FMA; ISO C mode turns contraction
# off) and -fno-math-errno (no errno branch after every sqrt), the same for all three columns, at
# -O2, where the expert baseline is fastest (-O3 and -Os are slower for it; the generated C is
# the same at all three). No fast-math: the runtime's guards need IEEE infinities and NaNs.
# Clang when installed, else the default compilers.
BENCH_TUNED_CC := $(or $(shell command -v clang 2>/dev/null),$(CC))
BENCH_TUNED_CXX := $(or $(shell command -v clang++ 2>/dev/null),$(CXX))
BENCH_TUNED_OPT := -O2 -march=native -ffp-contract=fast -fno-math-errno
BENCH_MUJOCO_VERSION := 4.0.1
BENCH_MUJOCO_STAMP := $(VENV)/.bench-mujoco
# Flags from the installed wheels (evaluated only when a bench recipe runs).
BENCH_PIN_CFLAGS = $(shell $(PY) bench/flags.py pinocchio-cflags)
BENCH_PIN_HEADER_ONLY_CFLAGS = $(shell $(PY) bench/flags.py pinocchio-header-only-cflags)
BENCH_CASADI_CFLAGS = $(shell $(PY) bench/flags.py casadi-cflags)
BENCH_MUJOCO_CFLAGS = $(shell $(PY) bench/flags.py mujoco-cflags)
BENCH_LIBS = $(shell $(PY) bench/flags.py libs)
BENCH_ROUNDS ?= 51
# The paper's two models: bench/run.py holds their reference loops and speed-up thresholds.
BENCH_MODELS := planar3 jemrms_sfa
BENCH_EXES := $(foreach m,$(BENCH_MODELS),$(foreach b,$(BENCH_BUILDS),$(BENCH_DIR)/$(m)/harness_$(b)))

.PHONY: bench bench-build bench-campaign

bench-build: $(BENCH_EXES)

# bench/run.py writes out/bench.json and docs/performance.md whole; bench/campaign.py then adds its
# key (campaign_throughput) to out/bench.json and replaces its own section ("Campaign throughput":
# the campaign engine on one and two local workers against the same runs bare, and the machine's
# own ceiling, the bare SIL one and two processes at a time).
bench: bench-build runtime
	$(PY) bench/run.py --models $(BENCH_MODELS) --rounds $(BENCH_ROUNDS) \
		--generic-flags "$(CC) $(GEN_CFLAGS); $(BENCH_GENERIC_CXX) $(BENCH_GENERIC_OPT)" \
		--tuned-flags "$(notdir $(BENCH_TUNED_CC)) / $(notdir $(BENCH_TUNED_CXX)) $(BENCH_TUNED_OPT)"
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

$(BENCH_DIR)/timing.o: bench/timing.cpp bench/timing.hpp
	@mkdir -p $(@D)
	$(CXX) $(BENCH_CXXFLAGS) -c $< -o $@

$(BENCH_DIR)/mujoco_rk4.o: bench/mujoco_rk4.c bench/mujoco_rk4.h $(BENCH_MUJOCO_STAMP)
	@mkdir -p $(@D)
	$(CC) -std=c99 -O2 -Wall $(BENCH_MUJOCO_CFLAGS) -c $< -o $@

# The expert baseline's model, built by the pin wheel's precompiled parser (set-up, not timed).
$(BENCH_DIR)/pin_model.o: bench/pin_model.cpp bench/pin_model.hpp | $(SETUP_STAMP)
	@mkdir -p $(@D)
	$(CXX) $(BENCH_CXXFLAGS) $(BENCH_PIN_CFLAGS) -c $< -o $@

# One model and one build: $(1) model, $(2) build, $(3) C compiler, $(4) C++ compiler, $(5)
# optimisation flags, $(6) the generated library.
define bench_build_rules
$(BENCH_DIR)/$(1)/$(2)/expert.o: bench/expert.cpp bench/expert.hpp bench/pin_model.hpp bench/rk4.hpp bench/config.hpp \
		generated/$(1)/manifest.json mk/bench.mk | $(SETUP_STAMP)
	@mkdir -p $$(@D)
	@echo "== bench: compiling the expert Pinocchio baseline for $(1), $(2) build (a minute or two)"
	$(4) $(BENCH_COLUMN_CXXFLAGS) $(5) $$(BENCH_PIN_HEADER_ONLY_CFLAGS) -DFBM_MODEL_HEADER='"$(1)_model.h"' \
		-Igenerated/$(1) -Iruntime_c -c $$< -o $$@

$(BENCH_DIR)/$(1)/$(2)/columns.o: bench/columns.cpp bench/columns.hpp bench/expert.hpp bench/rk4.hpp \
		$(BENCH_DIR)/$(1)/plain/$(1)_plain.c generated/$(1)/manifest.json mk/bench.mk
	@mkdir -p $$(@D)
	$(4) $(BENCH_COLUMN_CXXFLAGS) $(5) -DFBM_MODEL_HEADER='"$(1)_model.h"' -DBENCH_PLAIN_HEADER='"$(1)_plain.h"' \
		-Igenerated/$(1) -I$(BENCH_DIR)/$(1)/plain -Iruntime_c -c $$< -o $$@

$(BENCH_DIR)/$(1)/$(2)/plain.o: $(BENCH_DIR)/$(1)/plain/$(1)_plain.c mk/bench.mk
	@mkdir -p $$(@D)
	$(3) $(BENCH_COLUMN_CFLAGS) $(5) -c $$< -o $$@

$(BENCH_DIR)/$(1)/harness_$(2): $(BENCH_DIR)/$(1)/harness.o $(BENCH_DIR)/$(1)/$(2)/columns.o \
		$(BENCH_DIR)/$(1)/$(2)/expert.o $(BENCH_DIR)/$(1)/$(2)/plain.o $(6) $(BENCH_DIR)/pin_model.o \
		$(BENCH_DIR)/timing.o $(BENCH_DIR)/vm.o $(BENCH_DIR)/mujoco_rk4.o build/$(1)/libfbm_ctl.a
	$(CXX) $$^ -o $$@ $$(BENCH_LIBS)
endef

define bench_model_rules
# CasADi's plain code generation of the model (bench/plain.py)
$(BENCH_DIR)/$(1)/plain/$(1)_plain.c: generated/$(1)/manifest.json bench/plain.py $(GEN_SOURCES) $(BRIDGE) | $(SETUP_STAMP)
	@mkdir -p $$(@D)
	$(PY) bench/plain.py $(1) $$(@D)

$(BENCH_DIR)/$(1)/harness.o: bench/harness.cpp bench/columns.hpp bench/expert.hpp bench/config.hpp bench/timing.hpp \
		bench/vm.hpp bench/mujoco_rk4.h generated/$(1)/manifest.json $(RUNTIME_HEADERS) $(BENCH_MUJOCO_STAMP)
	@mkdir -p $$(@D)
	$(CXX) $(BENCH_CXXFLAGS) $$(BENCH_MUJOCO_CFLAGS) -DFBM_MODEL_HEADER='"$(1)_model.h"' -Igenerated/$(1) \
		-Iruntime_c -c $$< -o $$@

# the generated C of the tuned build
$(BENCH_DIR)/$(1)/tuned/$(1).o: generated/$(1)/manifest.json mk/bench.mk
	@mkdir -p $$(@D)
	$(BENCH_TUNED_CC) $(BENCH_COLUMN_CFLAGS) $(BENCH_TUNED_OPT) -c generated/$(1)/$(1).c -o $$@

$(BENCH_DIR)/$(1)/tuned/lib$(1).a: $(BENCH_DIR)/$(1)/tuned/$(1).o
	rm -f $$@ && ar rcs $$@ $$<
endef
$(foreach m,$(BENCH_MODELS),$(eval $(call bench_model_rules,$(m))))
$(foreach m,$(BENCH_MODELS),$(eval $(call bench_build_rules,$(m),generic,$(BENCH_GENERIC_CC),$(BENCH_GENERIC_CXX),\
	$(BENCH_GENERIC_OPT),build/$(m)/lib$(m).a)))
$(foreach m,$(BENCH_MODELS),$(eval $(call bench_build_rules,$(m),tuned,$(BENCH_TUNED_CC),$(BENCH_TUNED_CXX),\
	$(BENCH_TUNED_OPT),$(BENCH_DIR)/$(m)/tuned/lib$(m).a)))
