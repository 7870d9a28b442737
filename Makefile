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
MODELS := planar3

CC ?= cc
# Generated code: CasADi's own bar, strict C99; -Wno-unused-parameter is the one documented
# exception (CasADi's functions take arg/res/iw/w/mem whether they use them or not).
GEN_CFLAGS := -std=c99 -pedantic -Wall -Wextra -Werror -Wno-unused-parameter -O2 -fPIC

GEN_SOURCES := $(wildcard codegen/*.py) codegen/bridge/pin_casadi_bridge.cpp
SHARED_LIBS := $(foreach m,$(MODELS),build/$(m)/lib$(m).so)
STATIC_LIBS := $(foreach m,$(MODELS),build/$(m)/lib$(m).a)
MANIFESTS := $(foreach m,$(MODELS),generated/$(m)/manifest.json)

.PHONY: setup generate runtime test demo clean help path-scan

help:
	@echo "make setup     venv, Python packages, the Pinocchio-CasADi bridge (once)"
	@echo "make generate  C and manifest.json for every model into generated/"
	@echo "make runtime   shared and static libraries of the generated code into build/"
	@echo "make test      everything above, then the test suite"
	@echo "make demo      everything above, then the path scans (default target)"

setup: $(SETUP_STAMP) $(BRIDGE)

$(SETUP_STAMP): pyproject.toml
	@echo "== setup: creating $(VENV) and installing packages"
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $@

$(BRIDGE): codegen/bridge/pin_casadi_bridge.cpp codegen/bridge.py $(SETUP_STAMP)
	@echo "== setup: building the Pinocchio-CasADi bridge (about 2 minutes, 4 GB)"
	$(FBM) build-bridge

generate: $(MANIFESTS)

runtime: $(SHARED_LIBS) $(STATIC_LIBS)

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
endef
$(foreach m,$(MODELS),$(eval $(call model_rules,$(m))))

path-scan: runtime
	@for m in $(MODELS); do echo "== det A along the path of $$m"; $(FBM) path-scan $$m; done

test: runtime
	$(PY) -m pytest

demo: runtime path-scan
	@echo "== demo done (the scenarios, figures and report are not built yet)"

clean:
	rm -rf build out
