# Make-driven build of the flexible-base reaction-control toolchain.
# On a fresh machine `make test` or `make demo` is the only command needed: every target
# depends on `setup`, which creates .venv and installs everything from the package registries.

SHELL := /bin/bash
.DEFAULT_GOAL := demo

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
FBM := $(VENV)/bin/fbm
SETUP_STAMP := $(VENV)/.installed
BRIDGE := build/bridge/pin_casadi_bridge
MODELS := planar3 jemrms_sfa

CC ?= cc
# Generated code: CasADi's own bar, strict C99; -Wno-unused-parameter is the one documented
# exception (CasADi's functions take arg/res/iw/w/mem whether they use them or not).
GEN_CFLAGS := -std=c99 -pedantic -Wall -Wextra -Werror -Wno-unused-parameter -O2 -fPIC

# The hand-written runtime: the flight-style bar (docs/flight.md), no exception.
RUNTIME_CFLAGS := -std=c99 -pedantic -Wall -Wextra -Wshadow -Wconversion -Wdouble-promotion \
	-Wfloat-equal -Wvla -Werror -O2
RUNTIME_LIB_SRC := ctl.c ctl_params.c genfn.c traj.c plant.c params.c sensors.c
RUNTIME_HEADERS := $(wildcard runtime_c/*.h)
TEST_HEADERS := $(wildcard runtime_c/tests/*.h)
# C unit tests run under the sanitizers (they link the generated code built normally).
CTEST_CFLAGS := $(filter-out -O2,$(RUNTIME_CFLAGS)) -O1 -g \
	-fsanitize=address,undefined,float-divide-by-zero -fno-sanitize-recover=all
CTESTS := test_ctl test_params test_sensors
# C tests of the runtime's own logic, linked with a test double of the generated functions
# (runtime_c/tests/model_double.c) instead of the model's C: scripted law outputs for the
# supervisor, closed-form oscillators for the plant.
CTESTS_DOUBLE := test_traj test_plant test_supervisor

# What generation runs: a change here reruns `fbm generate`, which leaves the files alone when
# the C it makes is the same (their digests cover the model's inputs and the C, not these).
GEN_SOURCES := $(wildcard codegen/*.py codegen/derive/*.py codegen/emit/*.py) codegen/derive/bridge/pin_casadi_bridge.cpp
SHARED_LIBS := $(foreach m,$(MODELS),build/$(m)/lib$(m).so)
STATIC_LIBS := $(foreach m,$(MODELS),build/$(m)/lib$(m).a)
SIL_EXES := $(foreach m,$(MODELS),build/$(m)/fbm_sil)
CTEST_EXES := $(foreach m,$(MODELS),$(foreach t,$(CTESTS) $(CTESTS_DOUBLE),build/$(m)/tests/$(t)))
MANIFESTS := $(foreach m,$(MODELS),generated/$(m)/manifest.json)
# The paper's six simulations, the two other versions of Sim. B and the switching-free law on the
# paper's paths (the report reads their logs).
PAPER_SCENARIOS := planar3/slow_vs planar3/slow_vs_off planar3/fast_vs_off planar3/fast_mc \
	jemrms_sfa/sim_a jemrms_sfa/sim_b jemrms_sfa/sim_b_printed jemrms_sfa/sim_b_auto \
	planar3/slow_sr planar3/fast_sr planar3/fast_sr_retime jemrms_sfa/sim_sr
PAPER_LOGS := $(PAPER_SCENARIOS:%=out/%.json)

.PHONY: setup generate runtime ctests test test-py demo clean help path-scan sim simulate report analyze sweep \
	campaigns

help:
	@echo "make setup     venv, Python packages, the Pinocchio-CasADi bridge (once)"
	@echo "make generate  C and manifest.json for every model into generated/"
	@echo "make runtime   libraries of the generated code, the C runtime and fbm_sil into build/"
	@echo "make sim SCENARIO=<model>/<name>   run one scenario, logs in out/<model>/"
	@echo "make test      everything above, the flight checks and the bench build, then the whole suite"
	@echo "make test-py   the Python suite on the built libraries (the rest skips with a reason)"
	@echo "make check     the flight-style checks of the C (docs/flight.md)"
	@echo "make simulate  the paper's six scenarios and the other two versions of Sim. B (logs in out/)"
	@echo "make analyze   linearised stability analysis along those runs (out/analysis/)"
	@echo "make report    figures and out/report.html from those logs"
	@echo "make sweep     the paper's switching and the switching-free law on 20 paths per model (docs/sweep.md)"
	@echo "make campaigns the shipped campaigns and singularity maps on Dask, out/campaigns/report.html"
	@echo "make demo      set-up, generation, build, the runs, analysis, figures, report (default target)"

setup: $(SETUP_STAMP) $(BRIDGE)

$(SETUP_STAMP): pyproject.toml
	@echo "== setup: creating $(VENV) and installing packages"
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $@

$(BRIDGE): codegen/derive/bridge/pin_casadi_bridge.cpp codegen/derive/bridge.py $(SETUP_STAMP)
	@echo "== setup: building the Pinocchio-CasADi bridge (about 2 minutes, 4 GB)"
	$(FBM) build-bridge

generate: $(MANIFESTS)

runtime: $(SHARED_LIBS) $(STATIC_LIBS) $(SIL_EXES)

# Per model: the manifest stands for generated/<model>/ (written last, in one atomic move).
define model_rules
generated/$(1)/manifest.json: models/$(1)/model.toml $(wildcard models/$(1)/*.urdf) $(GEN_SOURCES) $(BRIDGE) | $(SETUP_STAMP)
	@echo "== generate: $(1)"
	$(FBM) generate $(1)

build/$(1)/$(1).o: generated/$(1)/manifest.json
	@mkdir -p $$(@D)
	$(CC) $(GEN_CFLAGS) -c generated/$(1)/$(1).c -o $$@

build/$(1)/lib$(1).so: build/$(1)/$(1).o
	$(CC) -shared $$< -o $$@ -lm

build/$(1)/lib$(1).a: build/$(1)/$(1).o
	rm -f $$@ && ar rcs $$@ $$<

build/$(1)/runtime/%.o: runtime_c/%.c $(RUNTIME_HEADERS) generated/$(1)/manifest.json
	@mkdir -p $$(@D)
	$(CC) $(RUNTIME_CFLAGS) -DFBM_MODEL_HEADER='"$(1)_model.h"' -Igenerated/$(1) -Iruntime_c -c $$< -o $$@

build/$(1)/libfbm_ctl.a: $(foreach s,$(RUNTIME_LIB_SRC),build/$(1)/runtime/$(s:.c=.o))
	rm -f $$@ && ar rcs $$@ $$^

build/$(1)/fbm_sil: build/$(1)/runtime/sil.o build/$(1)/libfbm_ctl.a build/$(1)/lib$(1).a
	$(CC) $$^ -o $$@ -lm

build/$(1)/tests/%: runtime_c/tests/%.c $(addprefix runtime_c/,$(RUNTIME_LIB_SRC)) $(RUNTIME_HEADERS) $(TEST_HEADERS) build/$(1)/lib$(1).a
	@mkdir -p $$(@D)
	$(CC) $(CTEST_CFLAGS) -DFBM_MODEL_HEADER='"$(1)_model.h"' -Igenerated/$(1) -Iruntime_c \
		$$< $(addprefix runtime_c/,$(RUNTIME_LIB_SRC)) build/$(1)/lib$(1).a -o $$@ -lm

$(foreach t,$(CTESTS_DOUBLE),build/$(1)/tests/$(t)): build/$(1)/tests/%: runtime_c/tests/%.c runtime_c/tests/model_double.c \
		$(addprefix runtime_c/,$(RUNTIME_LIB_SRC)) $(RUNTIME_HEADERS) $(TEST_HEADERS) generated/$(1)/manifest.json
	@mkdir -p $$(@D)
	$(CC) $(CTEST_CFLAGS) -DFBM_MODEL_HEADER='"$(1)_model.h"' -Igenerated/$(1) -Iruntime_c \
		$$< runtime_c/tests/model_double.c $(addprefix runtime_c/,$(RUNTIME_LIB_SRC)) -o $$@ -lm
endef
$(foreach m,$(MODELS),$(eval $(call model_rules,$(m))))

# One log per scenario, rerun when its scenario file, the model's runtime or the model changes.
define scenario_rule
out/$(1).json: models/$(dir $(1))scenarios/$(notdir $(1)).toml build/$(dir $(1))fbm_sil
	$(FBM) simulate $(1)
endef
$(foreach s,$(PAPER_SCENARIOS),$(eval $(call scenario_rule,$(s))))

# The path sweep (docs/sweep.md): 20 paths per model, the paper's switching and the switching-free
# law on each (a few minutes; not part of test).
sweep: runtime
	$(FBM) sweep $(MODELS) --markdown docs/sweep.md

# The shipped robustness campaigns (models/<model>/campaigns/*.toml: every law on plants drawn around
# the model, sensors on) and the singularity maps, on a local Dask cluster; docs/campaigns.md.
# Not part of test (about 12 minutes on 2 cores).
CAMPAIGN_FILES := $(sort $(wildcard models/*/campaigns/*.toml))
campaigns: runtime
	$(FBM) campaign $(CAMPAIGN_FILES)
	$(FBM) singularity-map $(MODELS)
	$(FBM) campaign-report

path-scan: runtime
	@for m in $(MODELS); do echo "== det A along the path of $$m"; $(FBM) path-scan $$m; done

simulate: $(PAPER_LOGS)

# Linearised stability analysis along the logged runs of both models (out/analysis/).
analyze: $(PAPER_LOGS)
	@echo "== analyze: poles, damping, Bode, switching LMI, self-motion along the runs"
	$(FBM) analyze $(PAPER_SCENARIOS)

report: $(PAPER_LOGS)
	@echo "== report: figures and out/report.html"
	$(FBM) report

sim: runtime
	@test -n "$(SCENARIO)" || { echo "usage: make sim SCENARIO=<model>/<name>"; exit 2; }
	$(FBM) simulate $(SCENARIO)

ctests: $(CTEST_EXES)

# The whole suite, everything built first (a missing build is then a failure, not a skip).
test: runtime ctests check bench-build
	FBM_REQUIRE_BUILDS=1 $(PY) -m pytest

# The Python suite on the libraries alone: what needs the C tests or the bench harness skips
# with the command that builds it.
test-py: runtime
	$(PY) -m pytest

demo: runtime analyze report
	@echo "== demo done: open out/report.html"

clean:
	rm -rf build out
include mk/bench.mk
include mk/flight.mk
