# Mural: one plain GNU Makefile.  See README.md.
#
#   make              libraries and tools into build/
#   make test         every unit test, fuzz-corpus replay and integration test
#   make asan-test    unit tests under AddressSanitizer + UndefinedBehaviorSanitizer
#   make fuzz         libFuzzer targets, each run for FUZZ_SECONDS (default 30)
#   make bench        benchmarks (ratios against baselines measured in the same run)
#   make demo         local cluster, built-in scene, PNGs
#   make install PREFIX=/usr/local
#
# Sources are found by wildcard: a new core/x.c joins libmuralcore.a, a new tools/x.c becomes
# build/bin/x (node programs: build/libexec/mural/x), a new tools/bench/x.c a benchmark in
# build/bench/x, a new tests/test_x.c a test driver.  Knobs: CC, OPT, WERROR=,
# SANITIZER=address|undefined|thread|address,undefined, DEBUG=1, BUILD=dir, OSMESA=0, MPI=1.
#
# MPI=1 (doc/mpi.md) also builds what lives in the four mpi/ folders, with $(MPICC) (default
# mpicc, Open MPI's or MPICH's wrapper) compiling and linking them: net/mpi/*.c into
# $(BUILD)/libmuralmpi.a, tools/mpi/x.c into $(BUILD)/bin/x (mural-mpi), tests/tools/mpi/x.c
# into $(BUILD)/tests/tools/x, tools/bench/mpi/x.c into $(BUILD)/bench/x (make benches);
# `make test MPI=1` then runs tests/integration/mpi.sh too.
# Without MPI=1 those folders are left out and nothing needs an MPI.  Use another BUILD for
# it (e.g. BUILD=build-mpi), so the two builds never share objects.

CC       ?= cc
OPT      ?= -O2 -g
WERROR   ?= -Werror
BUILD    ?= build
PREFIX   ?= /usr/local
FUZZ_SECONDS ?= 30
SANITIZER ?=

WARN = -Wall -Wextra -Wpedantic $(WERROR) -Wshadow -Wundef -Wwrite-strings \
       -Wstrict-prototypes -Wmissing-prototypes -Wold-style-definition
CPPFLAGS += -D_POSIX_C_SOURCE=200809L -I.
CFLAGS   += -std=c99 $(OPT) $(WARN) -MMD -MP $(EXTRA_CFLAGS)
LDLIBS   += -lz -lpthread -lm

# DEBUG=1: the ALWAYS/NEVER defensive branches of core/err.h assert (asan-test sets it).
ifneq ($(DEBUG),)
CPPFLAGS += -DMURAL_DEBUG=1
endif

ifneq ($(SANITIZER),)
CFLAGS  += -fsanitize=$(SANITIZER) -fno-sanitize-recover=all -fno-omit-frame-pointer
LDFLAGS += -fsanitize=$(SANITIZER)
endif

# OSMesa is optional: built when pkg-config finds it (OSMESA=0 turns it off).
OSMESA ?= $(shell pkg-config --exists osmesa 2>/dev/null && echo 1 || echo 0)
ifeq ($(OSMESA),1)
CPPFLAGS += -DMURAL_HAVE_OSMESA=1 $(shell pkg-config --cflags osmesa)
LDLIBS   := $(shell pkg-config --libs osmesa) $(LDLIBS)
else
CPPFLAGS += -DMURAL_HAVE_OSMESA=0
endif

rwildcard = $(foreach d,$(wildcard $(1:=/*)),$(call rwildcard,$d,$2) $(filter $(subst *,%,$2),$d))

CORE_SRC   := $(sort $(call rwildcard,core,*.c))
NET_SRC    := $(sort $(call rwildcard,net,*.c))
RENDER_SRC := $(sort $(call rwildcard,render,*.c))
TOOLLIB_SRC:= $(sort $(wildcard tools/lib/*.c))
TOOL_SRC   := $(sort $(wildcard tools/*.c))
BENCH_SRC  := $(sort $(wildcard tools/bench/*.c))
TESTTOOL_SRC := $(sort $(wildcard tests/tools/*.c))
TEST_SRC   := $(sort $(wildcard tests/test_*.c))
FUZZ_SRC   := $(sort $(wildcard tests/fuzz/fuzz_*.c))
NET_SRC    := $(filter-out net/mpi/%,$(NET_SRC))
MPI        ?=
MPICC      ?= mpicc
MPI_LIB_SRC  := $(if $(filter 1,$(MPI)),$(sort $(wildcard net/mpi/*.c)))
MPI_TOOL_SRC := $(if $(filter 1,$(MPI)),$(sort $(wildcard tools/mpi/*.c)))
MPI_TEST_SRC := $(if $(filter 1,$(MPI)),$(sort $(wildcard tests/tools/mpi/*.c)))
MPI_BENCH_SRC:= $(if $(filter 1,$(MPI)),$(sort $(wildcard tools/bench/mpi/*.c)))

obj = $(patsubst %.c,$(BUILD)/obj/%.o,$(1))
LIBCORE   := $(BUILD)/libmuralcore.a
LIBNET    := $(BUILD)/libmuralnet.a
LIBRENDER := $(BUILD)/libmuralrender.a
LIBTOOLS  := $(BUILD)/libmuraltools.a
LIBS      := $(LIBRENDER) $(LIBNET) $(LIBCORE)
# Programs, test drivers and benchmarks also link the tools' helpers (tools/lib/).
PLIBS     := $(LIBTOOLS) $(LIBS)

# Node programs (the only ones murald spawns) go to libexec/mural/, apart from murald and the
# user's programs, in the build tree as in the install tree (doc/murald.md, "Install layout").
NODE_PROGS := mural-node
USER_PROGS := murald mural mural-render mural-imgdiff
TOOLS  := $(patsubst tools/%.c,$(BUILD)/bin/%,$(filter-out $(NODE_PROGS:%=tools/%.c),$(TOOL_SRC)))
NODES  := $(NODE_PROGS:%=$(BUILD)/libexec/mural/%)
BENCHES:= $(patsubst tools/bench/%.c,$(BUILD)/bench/%,$(BENCH_SRC))
TESTTOOLS := $(patsubst tests/tools/%.c,$(BUILD)/tests/tools/%,$(TESTTOOL_SRC))
TESTS  := $(patsubst tests/%.c,$(BUILD)/tests/%,$(TEST_SRC))
REPLAY := $(patsubst tests/fuzz/%.c,$(BUILD)/replay/%,$(FUZZ_SRC))
FUZZERS:= $(patsubst tests/fuzz/%.c,$(BUILD)/fuzz/%,$(FUZZ_SRC))
LIBMPI := $(BUILD)/libmuralmpi.a
MPI_TOOLS := $(patsubst tools/mpi/%.c,$(BUILD)/bin/%,$(MPI_TOOL_SRC))
MPI_TESTTOOLS := $(patsubst tests/tools/mpi/%.c,$(BUILD)/tests/tools/%,$(MPI_TEST_SRC))
MPI_BENCHES := $(patsubst tools/bench/mpi/%.c,$(BUILD)/bench/%,$(MPI_BENCH_SRC))
USER_PROGS += $(MPI_TOOL_SRC:tools/mpi/%.c=%)

# Keep objects (they are intermediates of the pattern rules) so nothing rebuilds needlessly.
.SECONDARY:
Q = $(if $(V),,@)

.PHONY: all benches test unit-test asan-test fuzz bench demo install clean deps check
all: $(LIBS) $(TOOLS) $(NODES) $(MPI_TOOLS)
	@echo "mural: built in $(BUILD)/ (OSMesa backend: $(if $(filter 1,$(OSMESA)),yes,no); MPI: $(if $(filter 1,$(MPI)),yes,no))"

$(BUILD)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(if $(V),,@echo "  CC  $<")
	$(Q)$(CC) $(CPPFLAGS) $(CFLAGS) -c -o $@ $<

define mklib
$(1): $(call obj,$(2))
	@mkdir -p $$(dir $$@)
	@rm -f $$@
	$$(Q)$$(if $$^,ar rcs $$@ $$^,ar rcs $$@)
endef
$(eval $(call mklib,$(LIBCORE),$(CORE_SRC)))
$(eval $(call mklib,$(LIBNET),$(NET_SRC)))
$(eval $(call mklib,$(LIBRENDER),$(RENDER_SRC)))
$(eval $(call mklib,$(LIBTOOLS),$(TOOLLIB_SRC)))

# The MPI side (MPI=1 only): compiled and linked with $(MPICC).
ifeq ($(MPI),1)
$(eval $(call mklib,$(LIBMPI),$(MPI_LIB_SRC)))
$(call obj,$(MPI_LIB_SRC) $(MPI_TOOL_SRC) $(MPI_TEST_SRC) $(MPI_BENCH_SRC)): $(BUILD)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(if $(V),,@echo "  MPICC $<")
	$(Q)$(MPICC) $(CPPFLAGS) $(CFLAGS) -c -o $@ $<

$(MPI_TOOLS): $(BUILD)/bin/%: $(BUILD)/obj/tools/mpi/%.o $(LIBMPI) $(PLIBS)
	@mkdir -p $(dir $@)
	$(if $(V),,@echo "  LD  $@")
	$(Q)$(MPICC) $(LDFLAGS) -o $@ $< $(LIBMPI) $(PLIBS) $(LDLIBS)

$(MPI_TESTTOOLS): $(BUILD)/tests/tools/%: $(BUILD)/obj/tests/tools/mpi/%.o $(LIBMPI) $(PLIBS)
	@mkdir -p $(dir $@)
	$(if $(V),,@echo "  LD  $@")
	$(Q)$(MPICC) $(LDFLAGS) -o $@ $< $(LIBMPI) $(PLIBS) $(LDLIBS)

$(MPI_BENCHES): $(BUILD)/bench/%: $(BUILD)/obj/tools/bench/mpi/%.o $(LIBMPI) $(PLIBS)
	@mkdir -p $(dir $@)
	$(if $(V),,@echo "  LD  $@")
	$(Q)$(MPICC) $(LDFLAGS) -o $@ $< $(LIBMPI) $(PLIBS) $(LDLIBS)
endif

$(BUILD)/bin/%: $(BUILD)/obj/tools/%.o $(PLIBS)
	@mkdir -p $(dir $@)
	$(if $(V),,@echo "  LD  $@")
	$(Q)$(CC) $(LDFLAGS) -o $@ $< $(PLIBS) $(LDLIBS)

# mode 755 whatever the umask: murald refuses a group- or world-writable program directory
$(BUILD)/libexec/mural/%: $(BUILD)/obj/tools/%.o $(PLIBS)
	@install -d -m 755 $(BUILD)/libexec $(dir $@)
	$(if $(V),,@echo "  LD  $@")
	$(Q)$(CC) $(LDFLAGS) -o $@ $< $(PLIBS) $(LDLIBS)

$(BUILD)/bench/%: $(BUILD)/obj/tools/bench/%.o $(PLIBS)
	@mkdir -p $(dir $@)
	$(if $(V),,@echo "  LD  $@")
	$(Q)$(CC) $(LDFLAGS) -o $@ $< $(PLIBS) $(LDLIBS)

# Test drivers that run as tasks (tests/tools/): never installed, never in build/bin.
$(BUILD)/tests/tools/%: $(BUILD)/obj/tests/tools/%.o $(PLIBS)
	@mkdir -p $(dir $@)
	$(if $(V),,@echo "  LD  $@")
	$(Q)$(CC) $(LDFLAGS) -o $@ $< $(PLIBS) $(LDLIBS)

$(BUILD)/tests/%: $(BUILD)/obj/tests/%.o $(PLIBS)
	@mkdir -p $(dir $@)
	$(if $(V),,@echo "  LD  $@")
	$(Q)$(CC) $(LDFLAGS) -o $@ $< $(PLIBS) -lcmocka $(LDLIBS)

# Fuzz targets linked to a plain main() that replays files: part of `make test`.
$(BUILD)/replay/%: $(BUILD)/obj/tests/fuzz/%.o $(BUILD)/obj/tests/fuzz/replay_main.o $(PLIBS)
	@mkdir -p $(dir $@)
	$(if $(V),,@echo "  LD  $@")
	$(Q)$(CC) $(LDFLAGS) -o $@ $(filter %.o,$^) $(PLIBS) $(LDLIBS)

$(BUILD)/obj/tests/fuzz/replay_main.o: tests/fuzz/replay_main.c
	@mkdir -p $(dir $@)
	$(Q)$(CC) $(CPPFLAGS) $(CFLAGS) -c -o $@ $<

deps:
	@MPI=$(MPI) bash scripts/deps.sh

unit-test: $(TESTS) $(REPLAY) $(TOOLS) $(TESTTOOLS)
	@bash scripts/run-tests.sh $(BUILD) unit

test: deps
	@$(MAKE) --no-print-directory all $(TESTS) $(TESTTOOLS) $(MPI_TESTTOOLS) $(REPLAY)
	@MURAL_MPI=$(MPI) bash scripts/run-tests.sh $(BUILD) all

check: test

asan-test: deps
	@$(MAKE) --no-print-directory BUILD=build-asan SANITIZER=address,undefined DEBUG=1 OPT="-O1 -g" unit-test

# libFuzzer needs clang; each target runs FUZZ_SECONDS on a copy of its corpus.
fuzz: deps
	@$(MAKE) --no-print-directory BUILD=build-fuzz CC=clang OPT="-O1 -g" \
	  SANITIZER=address,undefined EXTRA_CFLAGS=-fsanitize=fuzzer-no-link $(patsubst tests/fuzz/%.c,build-fuzz/fuzz/%,$(FUZZ_SRC))
	@bash scripts/fuzz.sh build-fuzz $(FUZZ_SECONDS)

$(BUILD)/fuzz/%: $(BUILD)/obj/tests/fuzz/%.o $(PLIBS)
	@mkdir -p $(dir $@)
	$(if $(V),,@echo "  LD  $@")
	$(Q)$(CC) $(LDFLAGS) -fsanitize=fuzzer -o $@ $< $(PLIBS) $(LDLIBS)

benches: $(BENCHES) $(MPI_BENCHES)

bench: deps all benches
	@bash scripts/bench.sh $(BUILD)

demo: deps all
	@bash scripts/demo.sh $(BUILD)

# bin/ gets the user's programs, libexec/mural/ the node programs (the only directory an
# installed murald spawns from), share/man/ the man pages (doc/man/), share/mural/ the example
# scenes with their data and the user scripts, share/doc/mural/ README and doc/*.md;
# benchmarks, test drivers and the static libraries are never installed (doc/install.md).
# The scenes name their data as ../tests/data/ in the source tree and ../data/ installed.
INSTALL_SCRIPTS := scripts/local-cluster.sh scripts/render-orbit.sh
INSTALL_DATA    := tests/data/README.md tests/data/bunny.ply tests/data/liver.nhdr \
                   tests/data/cgal_liver_labels_438x353x165_uint8.raw.gz
MAN1 := $(filter-out $(if $(filter 1,$(MPI)),,doc/man/mural-mpi.1),$(sort $(wildcard doc/man/*.1)))
MAN5 := $(sort $(wildcard doc/man/*.5))
INST := $(DESTDIR)$(PREFIX)
install: all
	install -d -m 755 $(INST)/bin $(INST)/libexec $(INST)/libexec/mural $(INST)/share/man/man1 \
	  $(INST)/share/man/man5 $(INST)/share/mural $(INST)/share/mural/scenes $(INST)/share/mural/data \
	  $(INST)/share/mural/scripts $(INST)/share/doc/mural
	install -m 755 $(USER_PROGS:%=$(BUILD)/bin/%) $(INST)/bin/
	install -m 755 $(NODES) $(INST)/libexec/mural/
	install -m 644 $(MAN1) $(INST)/share/man/man1/
	install -m 644 $(MAN5) $(INST)/share/man/man5/
	for f in scenes/*.scene; do \
	  sed 's|\.\./tests/data/|../data/|' "$$f" > $(INST)/share/mural/scenes/$${f#scenes/} && \
	  chmod 644 $(INST)/share/mural/scenes/$${f#scenes/} || exit 1; done
	install -m 644 $(INSTALL_DATA) $(INST)/share/mural/data/
	install -m 755 $(INSTALL_SCRIPTS) $(INST)/share/mural/scripts/
	install -m 644 scripts/rundir.sh $(INST)/share/mural/scripts/
	install -m 644 README.md doc/*.md $(INST)/share/doc/mural/

clean:
	rm -rf build build-*/

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)
