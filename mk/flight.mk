# Flight-style checks of the runtime and the generated code. Included by the Makefile.
#
#   make check   every check below for every model; `make test` runs it before the test suite
#   make fuzz    libFuzzer on sil_params_parse for FUZZ_SECONDS per model (not part of test)
#
# What each check proves and what it does not, and the measured numbers: docs/flight.md.
# Everything is built under build/<model>/flight/ (and build/<model>/tests/test_faults*); the
# numbers of docs/flight.md are in build/<model>/flight/report.txt, printed at the end.

# The models checked: the paper's two. The fault injection (runtime_c/tests/test_faults.c)
# assumes a square A whose det A changes sign, which a redundant arm (m + k < n) does not have;
# `make check FLIGHT_MODELS="<model> ..."` runs every check on other models of models/.
FLIGHT_MODELS ?= planar3 jemrms_sfa

# The tools, from Debian's packages, installed only when one is missing (CI runs as root).
FLIGHT_APT_PACKAGES := cppcheck gcc-arm-none-eabi libnewlib-arm-none-eabi valgrind clang
FLIGHT_CLANG ?= clang
ARM_CC := arm-none-eabi-gcc
ARM_NM := arm-none-eabi-nm
# A Cortex-M7 with its double-precision FPU (fpv5-d16). casadi_int is `int`, the target's word,
# instead of CasADi's default `long long int` (64-bit arithmetic in software on this core):
# the generated code only sets it #ifndef, and the runtime uses the same macro (docs/flight.md).
ARM_FLAGS := -mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard -Dcasadi_int=int \
	-ffunction-sections -fdata-sections
ARM_LDFLAGS := --specs=nano.specs --specs=nosys.specs -Wl,--gc-sections
ARM_GEN_CFLAGS := $(filter-out -fPIC,$(GEN_CFLAGS))
STACK_FLAGS := -fstack-usage -fcallgraph-info=su
SAN_FLAGS := -O1 -g -fsanitize=address,undefined,float-divide-by-zero -fno-sanitize-recover=all
SAN_RUNTIME_CFLAGS := $(filter-out -O2,$(RUNTIME_CFLAGS)) $(SAN_FLAGS)
SAN_GEN_CFLAGS := $(filter-out -O2 -fPIC,$(GEN_CFLAGS)) $(SAN_FLAGS)
SAN_ENV := ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1
FUZZ_CFLAGS := -std=c99 -pedantic -Wall -Wextra -Werror -g -O1 \
	-fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
# The runtime that runs below ctl_step and the plant (libm only), and what the ARM image links.
FLIGHT_CORE := ctl ctl_params genfn traj plant
FLIGHT_IMAGE := ctl ctl_params genfn traj
# Library functions sil_params_parse may call (the loader is host side: see docs/flight.md).
PARSE_EXTERNALS := ^(strtod|strlen|memcmp|memcpy|memset|__errno_location|__errno)$$
# Largest accepted worst stack depth of ctl_step, ctl_init and plant_rk4, bytes, either target.
STACK_BUDGET ?= 16384
# Simulated seconds per scenario under valgrind (30 to 50 times slower than the code).
VALGRIND_MAX_TIME ?= 8
VALGRIND := valgrind -q --leak-check=full --errors-for-leak-kinds=all --error-exitcode=1
FUZZ_CHECK_RUNS ?= 200000
FUZZ_SECONDS ?= 600
FUZZ_OPTS = -seed=1 -max_len=8192 -timeout=10 -dict=tools/fuzz_params.dict -print_final_stats=1

FLIGHT_REPORTS := $(foreach m,$(FLIGHT_MODELS),build/$(m)/flight/report.txt)

.PHONY: check fuzz flight-tools flight-numbers

check: $(FLIGHT_REPORTS)
	@for r in $(FLIGHT_REPORTS); do echo "== $$r"; cat $$r; done
	@echo "== check: every flight check passed for $(FLIGHT_MODELS)"

# The stack and size tables of docs/flight.md, from this machine's reports (not part of `check`:
# the numbers are the compilers', and the docs keep the last ones written on purpose).
flight-numbers: $(FLIGHT_REPORTS)
	$(PY) tools/flight_numbers.py docs/flight.md $(FLIGHT_REPORTS)

flight-tools:
	@missing=""; \
	for t in cppcheck $(ARM_CC) valgrind $(FLIGHT_CLANG); do \
		command -v $$t >/dev/null 2>&1 || missing="$$missing $$t"; done; \
	if command -v $(ARM_CC) >/dev/null 2>&1 && \
		! test -f "$$($(ARM_CC) $(ARM_FLAGS) -print-file-name=libc_nano.a)"; then missing="$$missing newlib"; fi; \
	if command -v $(FLIGHT_CLANG) >/dev/null 2>&1 && ! ls "$$($(FLIGHT_CLANG) -print-resource-dir)"/lib/linux/libclang_rt.fuzzer-*.a >/dev/null 2>&1; \
		then missing="$$missing libFuzzer"; fi; \
	if [ -n "$$missing" ]; then \
		echo "== flight-tools: missing:$$missing; installing $(FLIGHT_APT_PACKAGES) from Debian"; \
		if [ "$$(id -u)" != 0 ]; then \
			echo "flight-tools: not root: run 'apt-get install -y $(FLIGHT_APT_PACKAGES)' as root"; exit 1; fi; \
		apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y $(FLIGHT_APT_PACKAGES); \
	fi

# Refused at compile time: casadi_real = float (runtime_c/fbm_model.h, docs/flight.md).
FLIGHT_M1 := $(firstword $(FLIGHT_MODELS))
build/flight/single-precision.ok: runtime_c/fbm_model.h runtime_c/ctl.c $(MANIFESTS)
	@mkdir -p $(@D)
	@echo "== check: a single-precision build is refused with a message"
	@if $(CC) $(RUNTIME_CFLAGS) -Dcasadi_real=float -DFBM_MODEL_HEADER='"$(FLIGHT_M1)_model.h"' \
		-Igenerated/$(FLIGHT_M1) -Iruntime_c -c runtime_c/ctl.c -o /dev/null 2>$@.log; then \
		echo "single precision compiled, but fbm_model.h should refuse it"; exit 1; fi
	@grep -q 'casadi_real must be double' $@.log || { cat $@.log; exit 1; }
	@grep -m1 'error:' $@.log | sed 's/^/  /'
	@touch $@

# The checkers themselves refuse what they claim to (recursion, VLA, pointer call, heap, ...).
build/flight/checkers.ok: tools/selftest_checkers.py tools/stack_depth.py tools/check_symbols.py
	@mkdir -p $(@D)
	@echo "== check: the stack and symbol checkers refuse small files that break their rules"
	@$(PY) tools/selftest_checkers.py $(CC) build/flight/selftest > $@.log 2>&1 || { cat $@.log; exit 1; }
	@tail -n 1 $@.log
	@touch $@

# No goto, setjmp or alloca in the runtime and the generated code (the rest by nm and -Wvla).
build/flight/source-rules.ok: $(wildcard runtime_c/*.c runtime_c/*.h) $(MANIFESTS)
	@mkdir -p $(@D)
	@echo "== check: no goto, setjmp, longjmp or alloca in runtime_c/ and generated/"
	@! grep -nwE 'goto|setjmp|longjmp|alloca' runtime_c/*.c runtime_c/*.h $(foreach m,$(FLIGHT_MODELS),generated/$(m)/$(m).c)
	@touch $@

fuzz: $(foreach m,$(FLIGHT_MODELS),build/$(m)/flight/fuzz/fuzz_params build/$(m)/flight/params/.stamp)
	@set -o pipefail; for m in $(FLIGHT_MODELS); do \
		echo "== fuzz: sil_params_parse of $$m for $(FUZZ_SECONDS) s"; \
		mkdir -p build/$$m/flight/fuzz/corpus; \
		build/$$m/flight/fuzz/fuzz_params $(FUZZ_OPTS) -max_total_time=$(FUZZ_SECONDS) \
			-artifact_prefix=build/$$m/flight/fuzz/ build/$$m/flight/fuzz/corpus build/$$m/flight/params \
			2>&1 | tail -n 12 || exit 1; \
	done

define flight_rules
FL_$(1) := build/$(1)/flight
FL_SCEN_$(1) := $(sort $(basename $(notdir $(wildcard models/$(1)/scenarios/*.toml))))
FL_HOST_OBJ_$(1) := $(foreach s,$(RUNTIME_LIB_SRC:.c=),build/$(1)/flight/host/$(s).o) build/$(1)/flight/host/$(1).o
FL_CG0_OBJ_$(1) := $(foreach s,$(RUNTIME_LIB_SRC:.c=),build/$(1)/flight/cg0/$(s).o) build/$(1)/flight/cg0/$(1).o
FL_ARM_OBJ_$(1) := $(foreach s,$(RUNTIME_LIB_SRC:.c=),build/$(1)/flight/arm/$(s).o) build/$(1)/flight/arm/$(1).o
FL_SAN_OBJ_$(1) := $(foreach s,$(RUNTIME_LIB_SRC:.c=) sil,build/$(1)/flight/san/$(s).o) build/$(1)/flight/san/$(1).o
FL_MODEL_$(1) := -DFBM_MODEL_HEADER='"$(1)_model.h"' -Igenerated/$(1) -Iruntime_c

# ---- Static: the analyser, cppcheck --------------------------------------------------------
build/$(1)/flight/analyzer.ok: $(wildcard runtime_c/*.c) $(RUNTIME_HEADERS) generated/$(1)/manifest.json | flight-tools
	@mkdir -p $$(@D)
	@echo "== check $(1): gcc -fanalyzer on runtime_c/*.c"
	@for s in runtime_c/*.c; do \
		$(CC) $(RUNTIME_CFLAGS) -fanalyzer $$(FL_MODEL_$(1)) -c $$$$s -o /dev/null || exit 1; done
	@touch $$@

# No finding is suppressed; a justified one would go to tools/cppcheck-suppressions.txt (with
# --suppressions-list here) and to docs/flight.md.
build/$(1)/flight/cppcheck.ok: $(wildcard runtime_c/*.c runtime_c/tests/test_faults.c runtime_c/tests/fuzz_params.c) \
		tools/arm_image.c build/$(1)/flight/fault_configs.h $(RUNTIME_HEADERS) $(TEST_HEADERS) generated/$(1)/manifest.json | flight-tools
	@mkdir -p $$(@D)
	@echo "== check $(1): cppcheck on runtime_c/*.c and the flight test sources"
	cppcheck --quiet --std=c99 --enable=warning,style,performance,portability --inconclusive \
		--error-exitcode=1 --template='{file}:{line}: {severity}: {message} [{id}]' \
		$$(FL_MODEL_$(1)) -I$$(FL_$(1)) runtime_c/*.c runtime_c/tests/test_faults.c \
		runtime_c/tests/fuzz_params.c tools/arm_image.c
	@touch $$@

# ---- Host objects with -fstack-usage and the call graph (-O2, as built for use) -------------
build/$(1)/flight/host/%.o: runtime_c/%.c $(RUNTIME_HEADERS) generated/$(1)/manifest.json
	@mkdir -p $$(@D)
	$(CC) $(RUNTIME_CFLAGS) -g $(STACK_FLAGS) $$(FL_MODEL_$(1)) -c $$< -o $$@

build/$(1)/flight/host/$(1).o: generated/$(1)/manifest.json
	@mkdir -p $$(@D)
	$(CC) $(GEN_CFLAGS) -g $(STACK_FLAGS) -c generated/$(1)/$(1).c -o $$@

# The same sources at -O0: the call graph as written (no inlining, no tail calls), for recursion.
build/$(1)/flight/cg0/%.o: runtime_c/%.c $(RUNTIME_HEADERS) generated/$(1)/manifest.json
	@mkdir -p $$(@D)
	$(CC) $(RUNTIME_CFLAGS) -O0 $(STACK_FLAGS) $$(FL_MODEL_$(1)) -c $$< -o $$@

build/$(1)/flight/cg0/$(1).o: generated/$(1)/manifest.json
	@mkdir -p $$(@D)
	$(CC) $(GEN_CFLAGS) -O0 $(STACK_FLAGS) -c generated/$(1)/$(1).c -o $$@

build/$(1)/flight/stack-host.txt: $$(FL_HOST_OBJ_$(1)) $$(FL_CG0_OBJ_$(1)) tools/stack_depth.py
	@echo "== check $(1): static frames, no recursion, worst stack depth (x86-64)"
	$(PY) tools/stack_depth.py --label "$(1) -O0 (call graph as written)" --prefix $(1)_ \
		--genfn-source runtime_c/ctl.c --genfn-source generated/$(1)/$(1)_model.h --genfn-source runtime_c/plant.c --entry ctl_step build/$(1)/flight/cg0 >/dev/null
	$(PY) tools/stack_depth.py --label "$(1) x86-64" --red-zone 128 --prefix $(1)_ --genfn-source runtime_c/ctl.c --genfn-source generated/$(1)/$(1)_model.h \
		--entry ctl_step --entry ctl_init --budget $(STACK_BUDGET) build/$(1)/flight/host > $$@.tmp
	$(PY) tools/stack_depth.py --label "$(1) x86-64" --red-zone 128 --prefix $(1)_ --genfn-source runtime_c/plant.c \
		--entry plant_rk4 --budget $(STACK_BUDGET) build/$(1)/flight/host | tail -n +2 >> $$@.tmp
	$(PY) tools/stack_depth.py --label "$(1) x86-64" --red-zone 128 --prefix $(1)_ --genfn-source runtime_c/ctl.c --genfn-source generated/$(1)/$(1)_model.h \
		--entry sil_params_parse --allow-external '$$(PARSE_EXTERNALS)' build/$(1)/flight/host | tail -n +2 >> $$@.tmp
	@mv $$@.tmp $$@

build/$(1)/flight/symbols.txt: $$(FL_HOST_OBJ_$(1)) $$(FL_ARM_OBJ_$(1)) tools/check_symbols.py
	@echo "== check $(1): no heap (nm -u), only libm below the controller"
	$(PY) tools/check_symbols.py --label "$(1) x86-64" --loader build/$(1)/flight/host/params.o \
		--core $(foreach s,$(FLIGHT_CORE),build/$(1)/flight/host/$(s).o) build/$(1)/flight/host/$(1).o > $$@.tmp
	$(PY) tools/check_symbols.py --nm $(ARM_NM) --label "$(1) cortex-m7" --loader build/$(1)/flight/arm/params.o \
		--core $(foreach s,$(FLIGHT_CORE),build/$(1)/flight/arm/$(s).o) build/$(1)/flight/arm/$(1).o >> $$@.tmp
	@mv $$@.tmp $$@

# ---- The Cortex-M7 build --------------------------------------------------------------------
build/$(1)/flight/arm/%.o: runtime_c/%.c $(RUNTIME_HEADERS) generated/$(1)/manifest.json | flight-tools
	@mkdir -p $$(@D)
	$(ARM_CC) $(RUNTIME_CFLAGS) $(ARM_FLAGS) $(STACK_FLAGS) $$(FL_MODEL_$(1)) -c $$< -o $$@

build/$(1)/flight/arm/$(1).o: generated/$(1)/manifest.json | flight-tools
	@mkdir -p $$(@D)
	$(ARM_CC) $(ARM_GEN_CFLAGS) $(ARM_FLAGS) $(STACK_FLAGS) -c generated/$(1)/$(1).c -o $$@

build/$(1)/flight/arm-image/image.elf: tools/arm_image.c $$(FL_ARM_OBJ_$(1))
	@mkdir -p $$(@D)
	$(ARM_CC) $(RUNTIME_CFLAGS) $(ARM_FLAGS) $$(FL_MODEL_$(1)) -c tools/arm_image.c -o $$(@D)/image.o
	$(ARM_CC) $(RUNTIME_CFLAGS) $(ARM_FLAGS) $$(FL_MODEL_$(1)) -DFBM_ARM_BASELINE -c tools/arm_image.c -o $$(@D)/base.o
	$(ARM_CC) $(ARM_FLAGS) $(ARM_LDFLAGS) -Wl,-Map=$$(@D)/image.map $$(@D)/image.o \
		$(foreach s,$(FLIGHT_IMAGE),build/$(1)/flight/arm/$(s).o) build/$(1)/flight/arm/$(1).o -lm -o $$@
	$(ARM_CC) $(ARM_FLAGS) $(ARM_LDFLAGS) $$(@D)/base.o -lm -o $$(@D)/base.elf

build/$(1)/flight/arm-size.txt: build/$(1)/flight/arm-image/image.elf tools/arm_size.py
	@echo "== check $(1): the Cortex-M7 build, sizes and stack"
	$(PY) tools/arm_size.py --label "$(1) cortex-m7" --prefix $(1)_ $$< build/$(1)/flight/arm-image/base.elf > $$@.tmp
	$(PY) tools/stack_depth.py --label "$(1) cortex-m7" --prefix $(1)_ --genfn-source runtime_c/ctl.c --genfn-source generated/$(1)/$(1)_model.h \
		--entry ctl_step --entry ctl_init --budget $(STACK_BUDGET) build/$(1)/flight/arm >> $$@.tmp
	$(PY) tools/stack_depth.py --label "$(1) cortex-m7" --prefix $(1)_ --genfn-source runtime_c/plant.c \
		--entry plant_rk4 --budget $(STACK_BUDGET) build/$(1)/flight/arm | tail -n +2 >> $$@.tmp
	@mv $$@.tmp $$@

# ---- The SIL under ASan and UBSan, and under valgrind ---------------------------------------
build/$(1)/flight/san/%.o: runtime_c/%.c $(RUNTIME_HEADERS) generated/$(1)/manifest.json
	@mkdir -p $$(@D)
	$(CC) $(SAN_RUNTIME_CFLAGS) $$(FL_MODEL_$(1)) -c $$< -o $$@

build/$(1)/flight/san/$(1).o: generated/$(1)/manifest.json
	@mkdir -p $$(@D)
	$(CC) $(SAN_GEN_CFLAGS) -c generated/$(1)/$(1).c -o $$@

build/$(1)/flight/san/fbm_sil: $$(FL_SAN_OBJ_$(1))
	$(CC) $(SAN_FLAGS) $$^ -o $$@ -lm

build/$(1)/flight/host-sil/sil.o: runtime_c/sil.c $(RUNTIME_HEADERS) generated/$(1)/manifest.json
	@mkdir -p $$(@D)
	$(CC) $(RUNTIME_CFLAGS) -g $$(FL_MODEL_$(1)) -c $$< -o $$@

build/$(1)/flight/host-sil/fbm_sil: build/$(1)/flight/host-sil/sil.o $$(FL_HOST_OBJ_$(1))
	$(CC) $$^ -o $$@ -lm

build/$(1)/flight/params/.stamp: $(wildcard models/$(1)/scenarios/*.toml models/$(1)/model.toml) \
		codegen/scenario.py tools/render_scenarios.py | $(SETUP_STAMP)
	@mkdir -p $$(@D)
	$(PY) tools/render_scenarios.py $(1) $$(@D) --max-time $(VALGRIND_MAX_TIME) >/dev/null
	@touch $$@

# Each scenario twice under the sanitizers (bit-identical CSV logs), the compressed one under
# valgrind (and its CSV identical to the sanitized build's: -O2 and -O1 give the same numbers).
build/$(1)/flight/runs/%.ok: build/$(1)/flight/san/fbm_sil build/$(1)/flight/host-sil/fbm_sil build/$(1)/flight/params/.stamp
	@mkdir -p $$(@D)/$$*
	@echo "== check $(1)/$$*: ASan+UBSan twice, valgrind"
	@rm -f $$(@D)/$$*/*
	set -o pipefail; $(SAN_ENV) build/$(1)/flight/san/fbm_sil build/$(1)/flight/params/$$*.params $$(@D)/$$*/san1 | tail -n 1
	$(SAN_ENV) build/$(1)/flight/san/fbm_sil build/$(1)/flight/params/$$*.params $$(@D)/$$*/san2 >/dev/null
	cmp $$(@D)/$$*/san1.csv $$(@D)/$$*/san2.csv
	diff <(grep -v 'wall_time\|"csv"' $$(@D)/$$*/san1.json) <(grep -v 'wall_time\|"csv"' $$(@D)/$$*/san2.json)
	set -o pipefail; $(VALGRIND) build/$(1)/flight/host-sil/fbm_sil build/$(1)/flight/params/$$*.short.params $$(@D)/$$*/vg | tail -n 1
	$(SAN_ENV) build/$(1)/flight/san/fbm_sil build/$(1)/flight/params/$$*.short.params $$(@D)/$$*/san_short >/dev/null
	cmp $$(@D)/$$*/vg.csv $$(@D)/$$*/san_short.csv
	@touch $$@

# ---- Fault injection --------------------------------------------------------------------------
build/$(1)/flight/fault_configs.h: build/$(1)/lib$(1).so tools/kinematic_singularity.py
	@mkdir -p $$(@D)
	$(PY) tools/kinematic_singularity.py $(1) build/$(1)/lib$(1).so $$@

build/$(1)/tests/test_faults: runtime_c/tests/test_faults.c build/$(1)/flight/fault_configs.h \
		$(addprefix runtime_c/,$(RUNTIME_LIB_SRC)) $(RUNTIME_HEADERS) $(TEST_HEADERS) build/$(1)/lib$(1).a
	@mkdir -p $$(@D)
	$(CC) $(CTEST_CFLAGS) $$(FL_MODEL_$(1)) -Ibuild/$(1)/flight $$< $(addprefix runtime_c/,$(RUNTIME_LIB_SRC)) \
		build/$(1)/lib$(1).a -o $$@ -lm

# Too small work memory: w (what the task names) and arg (what the laws really need: CasADi's
# SX functions ask for no w, see test_small_work).
build/$(1)/tests/test_faults_w1: runtime_c/tests/test_faults.c $(addprefix runtime_c/,$(RUNTIME_LIB_SRC)) \
		$(RUNTIME_HEADERS) $(TEST_HEADERS) build/$(1)/lib$(1).a
	@mkdir -p $$(@D)
	$(CC) $(CTEST_CFLAGS) -DFAULTS_SMALL_WORK -DGENFN_W_SIZE=1 $$(FL_MODEL_$(1)) $$< \
		$(addprefix runtime_c/,$(RUNTIME_LIB_SRC)) build/$(1)/lib$(1).a -o $$@ -lm

build/$(1)/tests/test_faults_arg1: runtime_c/tests/test_faults.c $(addprefix runtime_c/,$(RUNTIME_LIB_SRC)) \
		$(RUNTIME_HEADERS) $(TEST_HEADERS) build/$(1)/lib$(1).a
	@mkdir -p $$(@D)
	$(CC) $(CTEST_CFLAGS) -DFAULTS_SMALL_WORK -DFAULTS_EXPECT_REFUSED -DGENFN_ARG_SIZE=1 $$(FL_MODEL_$(1)) $$< \
		$(addprefix runtime_c/,$(RUNTIME_LIB_SRC)) build/$(1)/lib$(1).a -o $$@ -lm

build/$(1)/flight/faults.ok: build/$(1)/tests/test_faults build/$(1)/tests/test_faults_w1 build/$(1)/tests/test_faults_arg1
	@mkdir -p $$(@D)
	@for t in $$^; do \
		echo "== check $(1): $$$$t"; \
		$(SAN_ENV) $$$$t > $$$$t.log 2>&1; rc=$$$$?; \
		grep -E '^FAIL' $$$$t.log; tail -n 1 $$$$t.log; \
		[ $$$$rc -eq 0 ] && tail -n 1 $$$$t.log | grep -q ' 0 failed$$$$' || { tail -n 20 $$$$t.log; exit 1; }; \
	done
	@touch $$@

# ---- Bad parameter files and fuzzing ----------------------------------------------------------
build/$(1)/flight/badparams.ok: build/$(1)/flight/san/fbm_sil build/$(1)/flight/params/.stamp tools/check_sil_params.py
	@echo "== check $(1): bad parameter files, arguments and an interrupted run, at the executable"
	@$(PY) tools/check_sil_params.py build/$(1)/flight/san/fbm_sil \
		build/$(1)/flight/params/$$(firstword $$(FL_SCEN_$(1))).short.params build/$(1)/flight/badparams \
		> build/$(1)/flight/badparams.log 2>&1; rc=$$$$?; \
		grep -E '^FAIL' build/$(1)/flight/badparams.log; tail -n 1 build/$(1)/flight/badparams.log; exit $$$$rc
	@touch $$@

build/$(1)/flight/fuzz/fuzz_params: runtime_c/tests/fuzz_params.c runtime_c/params.c runtime_c/ctl_params.c \
		$(RUNTIME_HEADERS) generated/$(1)/manifest.json | flight-tools
	@mkdir -p $$(@D)
	$(FLIGHT_CLANG) $(FUZZ_CFLAGS) $$(FL_MODEL_$(1)) runtime_c/tests/fuzz_params.c runtime_c/params.c \
		runtime_c/ctl_params.c -o $$@ -lm

build/$(1)/flight/fuzz.ok: build/$(1)/flight/fuzz/fuzz_params build/$(1)/flight/params/.stamp tools/fuzz_params.dict
	@mkdir -p build/$(1)/flight/fuzz/corpus
	@echo "== check $(1): libFuzzer on sil_params_parse, $(FUZZ_CHECK_RUNS) inputs"
	@build/$(1)/flight/fuzz/fuzz_params $(FUZZ_OPTS) -runs=$(FUZZ_CHECK_RUNS) -max_total_time=300 \
		-artifact_prefix=build/$(1)/flight/fuzz/ build/$(1)/flight/fuzz/corpus build/$(1)/flight/params \
		> build/$(1)/flight/fuzz.log 2>&1 || { tail -n 40 build/$(1)/flight/fuzz.log; exit 1; }
	@grep -E '^Done|stat::number_of_executed_units' build/$(1)/flight/fuzz.log
	@touch $$@

# ---- The report: every check of the model, cheapest first ---------------------------------
build/$(1)/flight/report.txt: build/flight/checkers.ok build/flight/single-precision.ok build/flight/source-rules.ok \
		build/$(1)/flight/analyzer.ok build/$(1)/flight/cppcheck.ok build/$(1)/flight/stack-host.txt \
		build/$(1)/flight/symbols.txt build/$(1)/flight/arm-size.txt build/$(1)/flight/faults.ok \
		build/$(1)/flight/badparams.ok build/$(1)/flight/fuzz.ok \
		$$(foreach s,$$(FL_SCEN_$(1)),build/$(1)/flight/runs/$$(s).ok)
	@{ cat build/$(1)/flight/symbols.txt build/$(1)/flight/stack-host.txt build/$(1)/flight/arm-size.txt; \
		for t in test_faults test_faults_w1 test_faults_arg1; do \
			echo "$(1) $$$$t: $$$$(tail -n 1 build/$(1)/tests/$$$$t.log)"; done; \
		echo "$(1) bad parameter files: $$$$(tail -n 1 build/$(1)/flight/badparams.log)"; \
		echo "$(1) fuzzing: $$$$(grep -m1 '^Done' build/$(1)/flight/fuzz.log)"; \
		echo "$(1) scenarios under ASan+UBSan (twice, identical CSV) and valgrind: $$(FL_SCEN_$(1))"; \
	} > $$@
endef
$(foreach m,$(FLIGHT_MODELS),$(eval $(call flight_rules,$(m))))
