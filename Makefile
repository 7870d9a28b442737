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
# Models are discovered: every models/<name>/model.toml, plus the folders given as
# MODEL_DIRS="path/to/arm ..." (models kept elsewhere; a folder's name is its model's name).
# GEN_DIR and BUILD_DIR say where the per-model rules below write (the checks and the bench of
# mk/ keep generated/ and build/); the tests build a model in a temporary folder with them.
MODEL_DIRS ?=
GEN_DIR ?= generated
BUILD_DIR ?= build
IN_TREE_MODELS := $(patsubst models/%/model.toml,%,$(wildcard models/*/model.toml))
MODEL_FOLDERS := $(IN_TREE_MODELS:%=models/%) $(patsubst %/,%,$(MODEL_DIRS))
MODELS := $(notdir $(MODEL_FOLDERS))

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
SHARED_LIBS := $(foreach m,$(MODELS),$(BUILD_DIR)/$(m)/lib$(m).so)
STATIC_LIBS := $(foreach m,$(MODELS),$(BUILD_DIR)/$(m)/lib$(m).a)
SIL_EXES := $(foreach m,$(MODELS),$(BUILD_DIR)/$(m)/fbm_sil)
CTEST_EXES := $(foreach m,$(MODELS),$(foreach t,$(CTESTS) $(CTESTS_DOUBLE),$(BUILD_DIR)/$(m)/tests/$(t)))
MANIFESTS := $(foreach m,$(MODELS),$(GEN_DIR)/$(m)/manifest.json)
# The paper's six simulations, the two other versions of Sim. B and the switching-free law on the
# paper's paths (the report reads their logs).
PAPER_SCENARIOS := planar3/slow_vs planar3/slow_vs_off planar3/fast_vs_off planar3/fast_mc \
	jemrms_sfa/sim_a jemrms_sfa/sim_b jemrms_sfa/sim_b_printed jemrms_sfa/sim_b_auto \
	planar3/slow_sr planar3/fast_sr planar3/fast_sr_retime jemrms_sfa/sim_sr
PAPER_LOGS := $(PAPER_SCENARIOS:%=out/%.json)

.PHONY: setup generate runtime ctests test test-py demo clean help path-scan sim simulate report analyze \
	sweep example browser campaigns

help:
	@echo "make setup     venv, Python packages, the Pinocchio-CasADi bridge (once)"
	@echo "make generate  C and manifest.json for every model into generated/"
	@echo "make runtime   libraries of the generated code, the C runtime and fbm_sil into build/"
	@echo "make sim SCENARIO=<model>/<name>   run one scenario, logs in out/<model>/"
	@echo "make test      everything above, the flight checks and the bench build, then the whole suite"
	@echo "make test-py   the Python suite on the built libraries (the rest skips with a reason)"
	@echo "make check     the flight-style checks of the C (docs/flight.md)"
	@echo "make flight-numbers  docs/flight.md's stack and size tables from the checks' reports"
	@echo "make simulate  the paper's six scenarios and the other two versions of Sim. B (logs in out/)"
	@echo "make analyze   linearised stability analysis along those runs (out/analysis/)"
	@echo "make report    figures and out/report.html from those logs"
	@echo "make sweep     the paper's switching and the switching-free law on 20 paths per model (docs/sweep.md)"
	@echo "make campaigns the shipped campaigns and singularity maps on Dask, out/campaigns/report.html"
	@echo "make demo      set-up, generation, build, the runs, analysis, figures, report (default target)"
	@echo "make example   docs/own-robot.md on the Franka Panda (installs example-robot-data): models/panda/, out/panda/"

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

# Per model ($(1): its name, $(2): its folder): the manifest stands for the generated folder
# (written last, in one atomic move).
define model_rules
$(GEN_DIR)/$(1)/manifest.json: $(2)/model.toml $(wildcard $(2)/*.urdf) $(GEN_SOURCES) $(BRIDGE) | $(SETUP_STAMP)
	@echo "== generate: $(1)"
	$(FBM) generate $(2) --into $(GEN_DIR)

$(BUILD_DIR)/$(1)/$(1).o: $(GEN_DIR)/$(1)/manifest.json
	@mkdir -p $$(@D)
	$(CC) $(GEN_CFLAGS) -c $$(<D)/$(1).c -o $$@

$(BUILD_DIR)/$(1)/lib$(1).so: $(BUILD_DIR)/$(1)/$(1).o
	$(CC) -shared $$< -o $$@ -lm

$(BUILD_DIR)/$(1)/lib$(1).a: $(BUILD_DIR)/$(1)/$(1).o
	rm -f $$@ && ar rcs $$@ $$<

$(BUILD_DIR)/$(1)/runtime/%.o: runtime_c/%.c $(RUNTIME_HEADERS) $(GEN_DIR)/$(1)/manifest.json
	@mkdir -p $$(@D)
	$(CC) $(RUNTIME_CFLAGS) -DFBM_MODEL_HEADER='"$(1)_model.h"' -I$(GEN_DIR)/$(1) -Iruntime_c -c $$< -o $$@

$(BUILD_DIR)/$(1)/libfbm_ctl.a: $(foreach s,$(RUNTIME_LIB_SRC),$(BUILD_DIR)/$(1)/runtime/$(s:.c=.o))
	rm -f $$@ && ar rcs $$@ $$^

$(BUILD_DIR)/$(1)/fbm_sil: $(BUILD_DIR)/$(1)/runtime/sil.o $(BUILD_DIR)/$(1)/libfbm_ctl.a $(BUILD_DIR)/$(1)/lib$(1).a
	$(CC) $$^ -o $$@ -lm

$(BUILD_DIR)/$(1)/tests/%: runtime_c/tests/%.c $(addprefix runtime_c/,$(RUNTIME_LIB_SRC)) $(RUNTIME_HEADERS) $(TEST_HEADERS) $(BUILD_DIR)/$(1)/lib$(1).a
	@mkdir -p $$(@D)
	$(CC) $(CTEST_CFLAGS) -DFBM_MODEL_HEADER='"$(1)_model.h"' -I$(GEN_DIR)/$(1) -Iruntime_c \
		$$< $(addprefix runtime_c/,$(RUNTIME_LIB_SRC)) $(BUILD_DIR)/$(1)/lib$(1).a -o $$@ -lm

$(foreach t,$(CTESTS_DOUBLE),$(BUILD_DIR)/$(1)/tests/$(t)): $(BUILD_DIR)/$(1)/tests/%: runtime_c/tests/%.c runtime_c/tests/model_double.c \
		$(addprefix runtime_c/,$(RUNTIME_LIB_SRC)) $(RUNTIME_HEADERS) $(TEST_HEADERS) $(GEN_DIR)/$(1)/manifest.json
	@mkdir -p $$(@D)
	$(CC) $(CTEST_CFLAGS) -DFBM_MODEL_HEADER='"$(1)_model.h"' -I$(GEN_DIR)/$(1) -Iruntime_c \
		$$< runtime_c/tests/model_double.c $(addprefix runtime_c/,$(RUNTIME_LIB_SRC)) -o $$@ -lm
endef
$(foreach f,$(MODEL_FOLDERS),$(eval $(call model_rules,$(notdir $(f)),$(f))))

# One log per scenario, rerun when its scenario file, the model's runtime or the model changes.
define scenario_rule
out/$(1).json: models/$(dir $(1))scenarios/$(notdir $(1)).toml build/$(dir $(1))fbm_sil
	$(FBM) simulate $(1)
endef
$(foreach s,$(PAPER_SCENARIOS),$(eval $(call scenario_rule,$(s))))

# The path sweep (docs/sweep.md): 20 paths per model with a sweep.toml, the paper's switching and
# the switching-free law on each (a few minutes; not part of test).
SWEEP_MODELS := $(patsubst models/%/sweep.toml,%,$(wildcard models/*/sweep.toml))
sweep: runtime
	$(FBM) sweep $(SWEEP_MODELS) --markdown docs/sweep.md

# The shipped robustness campaigns (models/<model>/campaigns/*.toml: every law on plants drawn around
# the model, sensors on) and the singularity maps, on a local Dask cluster; docs/campaigns.md.
# Not part of test (about 12 minutes on 2 cores).
CAMPAIGN_FILES := $(sort $(wildcard models/*/campaigns/*.toml))
CAMPAIGN_MODELS := $(patsubst models/%/campaigns,%,$(wildcard models/*/campaigns))
campaigns: runtime
	$(FBM) campaign $(CAMPAIGN_FILES)
	$(FBM) singularity-map $(CAMPAIGN_MODELS)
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

# The whole suite, everything built first (a missing build is then a failure, not a skip). The
# suite opens the analysis page and the report in Chromium (tests/test_browser.py): both are
# written first, the analysis before the report that links it.
test: runtime ctests check bench-build browser
	@$(MAKE) --no-print-directory analyze
	@$(MAKE) --no-print-directory report
	FBM_REQUIRE_BUILDS=1 $(PY) -m pytest

# The Python suite on the libraries alone: what needs the C tests or the bench harness skips
# with the command that builds it.
test-py: runtime
	$(PY) -m pytest

demo: runtime analyze report
	@echo "== demo done: open out/report.html"

clean:
	rm -rf build out

# The walk of docs/own-robot.md on a real robot: the Franka Panda URDF of the example-robot-data
# package (PyPI, about 130 MB, installed on demand, not part of `test`) on a 2-DOF flexible mount.
# models/panda/ is written once (by `fbm new-model`) and then left as it is.
EXAMPLE_PACKAGE := example-robot-data==6.0.0
EXAMPLE_STAMP := $(VENV)/.example-robot-data
EXAMPLE_URDF = $(shell $(PY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf

$(EXAMPLE_STAMP): | $(SETUP_STAMP)
	@echo "== example: installing $(EXAMPLE_PACKAGE) (about 130 MB)"
	$(PY) -m pip install --quiet $(EXAMPLE_PACKAGE)
	touch $@

models/panda/model.toml: | $(EXAMPLE_STAMP) $(BRIDGE)
	@echo "== example: fbm new-model panda from the Panda URDF, on a mount of springs along x and y"
	$(FBM) new-model panda --urdf $(EXAMPLE_URDF) --mount x,y

example: models/panda/model.toml
	@echo "== example: generate and build (models/panda/ is discovered like any model)"
	@$(MAKE) --no-print-directory build/panda/fbm_sil build/panda/libpanda.so
	$(FBM) path-scan panda
	$(FBM) simulate panda/first
	$(FBM) analyze panda/first --out out/panda --logs out
	$(FBM) report panda/first
	@echo "== example done: open out/panda/report.html"

# Headless Chromium for the browser test of the reports (Debian's package, installed when missing;
# CI runs as root).
CHROMIUM := /usr/bin/chromium
$(CHROMIUM):
	@echo "== browser: installing chromium from Debian (the browser test of the reports)"
	@if [ "$$(id -u)" != 0 ]; then echo "browser: not root: run 'apt-get install -y chromium' as root"; exit 1; fi
	apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y chromium

browser: $(CHROMIUM)
include mk/bench.mk
include mk/flight.mk
