# shearcell: build, run and test.  `make run` and `make test` install what is
# missing first (run/install-deps.sh: Debian packages and a local .venv).
CC       := mpicc
PKGS     := hdf5-openmpi fftw3 gsl inih
REVISION := $(shell git describe --always --dirty 2>/dev/null || echo unknown)
OPTFLAGS ?= -O3 -march=native
CFLAGS   := -std=c11 -D_DEFAULT_SOURCE $(OPTFLAGS) -fno-math-errno -g -Wall -Wextra -Werror -Iinclude $(EXTRA_CFLAGS)
PKG_CFLAGS = $(shell pkg-config --cflags $(PKGS) 2>/dev/null)
PKG_LIBS   = $(shell pkg-config --libs $(PKGS) 2>/dev/null) -lm
BUILD    ?= build
NP       ?= 2
MPIRUN   := mpirun --oversubscribe $(if $(filter 0,$(shell id -u)),--allow-run-as-root,)
export OMPI_ALLOW_RUN_AS_ROOT=1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1

LIB_SRC  := $(filter-out src/main.c,$(wildcard src/*.c))
LIB_OBJ  := $(LIB_SRC:src/%.c=$(BUILD)/obj/%.o)
UNIT_SRC := $(wildcard tests/unit/test_*.c)
UNIT_BIN := $(UNIT_SRC:tests/unit/%.c=$(BUILD)/tests/%)
MPI_SRC  := $(wildcard tests/mpi/*.c)
MPI_BIN  := $(MPI_SRC:tests/mpi/%.c=$(BUILD)/tests/%)
TEST_BIN := $(UNIT_BIN) $(MPI_BIN)
LAUNCHERS := bin/shearcell-post bin/shearcell-sweep

.PHONY: all deps run test test-bin test-unit test-mpi test-python bench bench-lub clean
all: bin/shearcell $(LAUNCHERS) post/shearcell_post/schema.json

# everything make test runs: the binary, the launchers, the C unit tests and MPI drivers
test-bin: all $(TEST_BIN)

deps:
	@bash run/install-deps.sh

$(BUILD)/obj/%.o: src/%.c $(wildcard include/*.h) | $(BUILD)/obj
	$(CC) $(CFLAGS) $(PKG_CFLAGS) -c $< -o $@

# only the provenance file sees the revision, so a commit does not rebuild everything
$(BUILD)/obj/version.o: CFLAGS += -DSHEARCELL_REVISION='"$(REVISION)"'
$(BUILD)/obj/version.o: $(BUILD)/revision.stamp
$(BUILD)/revision.stamp: FORCE | $(BUILD)/obj
	@echo '$(REVISION)' | cmp -s - $@ || echo '$(REVISION)' > $@
FORCE:

$(BUILD)/libshearcell.a: $(LIB_OBJ)
	ar rcs $@ $^

# the HDF5 schema for the Python reader, from the C tables (h5_schema.h); committed so
# that the tools work without a build; rewritten only when it changes
post/shearcell_post/schema.json: bin/shearcell
	@bin/shearcell --print-schema > $@.tmp && { cmp -s $@.tmp $@ && rm $@.tmp || mv $@.tmp $@; }

bin/shearcell: $(BUILD)/obj/main.o $(BUILD)/libshearcell.a | bin
	$(CC) $(CFLAGS) -o $@ $^ $(PKG_LIBS)

# bin/shearcell-post, bin/shearcell-sweep: the Python tools of post/ run from this checkout in
# .venv (post/launcher.sh.in with the tool's name filled in; rewritten when the template changes)
$(LAUNCHERS): bin/shearcell-%: post/launcher.sh.in | bin
	@sed 's/@TOOL@/$*/g' $< > $@.tmp && chmod +x $@.tmp && mv -f $@.tmp $@

$(BUILD)/tests/%: tests/unit/%.c tests/unit/test_support.h $(BUILD)/libshearcell.a | $(BUILD)/tests
	$(CC) $(CFLAGS) $(PKG_CFLAGS) -Itests/unit -o $@ $< $(BUILD)/libshearcell.a $(PKG_LIBS) -lcmocka

$(BUILD)/tests/mpi_%: tests/mpi/mpi_%.c $(BUILD)/libshearcell.a | $(BUILD)/tests
	$(CC) $(CFLAGS) $(PKG_CFLAGS) -o $@ $< $(BUILD)/libshearcell.a $(PKG_LIBS)

$(BUILD)/obj $(BUILD)/tests bin:
	@mkdir -p $@

# The built-in default scene on $(NP) ranks, then its averaged observables and a figure.
# Its packing compacts from the steady-shear phi(J) = 0.70 to 0.767 under this
# small-amplitude oscillation; 8 strain of pre-shear (instead of the key's
# default 1) bring it to a steady state that passes shearcell-post's drift test.
RUN_DIR ?= shearcell-out
run: deps all
	$(MPIRUN) -np $(NP) bin/shearcell --set output.dir=$(RUN_DIR) --set run.pre_strain=8 $(RUN_ARGS)
	bin/shearcell-post summary $(RUN_DIR)
	bin/shearcell-post plot $(RUN_DIR) -o $(RUN_DIR)/figures

test: deps
	@$(MAKE) --no-print-directory test-bin
	@bash tests/run_all.sh

test-unit: all $(TEST_BIN)
	@bash tests/run_all.sh unit

test-mpi: all $(TEST_BIN)
	@bash tests/run_all.sh mpi

test-python: all
	@bash tests/run_all.sh python

# Speed against the LAMMPS peer (not part of make test): SIZES, REPS as in tests/bench/bench.sh.
bench: all
	@command -v lmp >/dev/null || bash run/install-deps.sh --bench
	@bash tests/bench/bench.sh

# Scheme 2 against scheme 1 per particle-step (not part of make test): JS, N, STEPS, REPS, SET
# as in tests/bench/bench_lub.sh.
bench-lub: all
	@bash tests/bench/bench_lub.sh

clean:
	rm -rf $(BUILD) bin

# A few frictional points of the strain-amplitude sweep (issue 17, docs/post.md "The study's
# figures and table"): run/campaigns/paper-quick.ini through the sweep queue, then extract and
# paper into $(PAPER_QUICK_OUT)/paper.  About 10 minutes on 2 cores; run it again to resume.
PAPER_QUICK_OUT ?= paper-quick-out
.PHONY: paper-quick
paper-quick: all
	bin/shearcell-sweep run run/campaigns/paper-quick.ini --out $(PAPER_QUICK_OUT)/sweep
	bin/shearcell-post extract $(PAPER_QUICK_OUT)/sweep/p*/ -o $(PAPER_QUICK_OUT)/small
	bin/shearcell-post paper $(PAPER_QUICK_OUT)/small -o $(PAPER_QUICK_OUT)/paper --ts-gamma0 10,0.33,0.033

# ---- reliability (docs/reliability.md): fuzzing, sanitizers, valgrind, kill loops.
# None of these is part of `make test`; each builds what it needs.
FUZZ_SECONDS ?= 60
SAN_BUILD    ?= build-san
SAN_BIN      ?= bin-san
SAN_FLAGS    := -O1 -g -Wno-format-truncation -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined
SAN_ENV      := ASAN_OPTIONS=detect_leaks=0:abort_on_error=0:halt_on_error=1 \
                LSAN_OPTIONS=suppressions=$(CURDIR)/tests/sanitize/lsan.supp:print_suppressions=0 \
                UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
.PHONY: fuzz check-sanitize check-sanitize-quick sanitize-build check-valgrind check-reliability

# libFuzzer on config_parse + config_validate (tests/fuzz/); installs clang if missing.
fuzz:
	@{ command -v clang && echo 'int LLVMFuzzerTestOneInput(const char *d, long n) { return (int)(d[0] + n) * 0; }' | \
	  clang -x c -fsanitize=fuzzer,address -o /dev/null -; } >/dev/null 2>&1 || { \
	  echo "make fuzz: installing clang and its sanitizer runtime (Debian; make test does not need them)"; \
	  S=$$( [ "$$(id -u)" -eq 0 ] || echo sudo ); $$S apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $$S apt-get install -y -qq --no-install-recommends clang libclang-rt-dev >/dev/null; }
	@mkdir -p $(BUILD)/fuzz/corpus
	clang -std=c11 -D_DEFAULT_SOURCE -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
	  -Wall -Wextra -Werror -Iinclude tests/fuzz/fuzz_config.c src/config.c src/error.c -linih -lm \
	  -o $(BUILD)/fuzz/fuzz_config
	$(BUILD)/fuzz/fuzz_config -max_total_time=$(FUZZ_SECONDS) -timeout=5 -rss_limit_mb=2048 -max_len=4096 \
	  -print_final_stats=1 -artifact_prefix=$(BUILD)/fuzz/ $(BUILD)/fuzz/corpus tests/fuzz/corpus

# Builds the binary and the C tests with ASan + UBSan into $(SAN_BUILD), $(SAN_BIN)
# (called by check-sanitize with BUILD=$(SAN_BUILD)); the normal build is untouched.
sanitize-build: $(BUILD)/obj/main.o $(BUILD)/libshearcell.a $(TEST_BIN)
	@mkdir -p $(SAN_BIN)
	$(CC) $(CFLAGS) -o $(SAN_BIN)/shearcell $(BUILD)/obj/main.o $(BUILD)/libshearcell.a $(PKG_LIBS)

# The C unit tests and the MPI scripts (all, or SAN_MPI_TESTS) against the sanitized build.
check-sanitize: deps
	@$(MAKE) --no-print-directory BUILD=$(SAN_BUILD) OPTFLAGS="$(SAN_FLAGS)" sanitize-build
	@$(MAKE) --no-print-directory bin/shearcell-post
	@env $(SAN_ENV) SHEARCELL_BIN=$(CURDIR)/$(SAN_BIN)/shearcell SHEARCELL_BUILD=$(CURDIR)/$(SAN_BUILD) \
	  SAN_MPI_TESTS="$(SAN_MPI_TESTS)" bash tests/sanitize/run_sanitized.sh $(SAN_BUILD)

# What CI runs on every change: the unit tests and a frictional 2-rank run through the stepping
# kernel, halo exchange, checkpoint and restart on other rank counts (test_restart_equivalence),
# plus the bad-input refusals, all under ASan + UBSan.
check-sanitize-quick:
	@$(MAKE) --no-print-directory check-sanitize SAN_MPI_TESTS="test_restart_equivalence test_bad_input"

# valgrind memcheck on a short 2-rank run (Open MPI's noise suppressed).
check-valgrind: all
	@bash tests/sanitize/valgrind_run.sh

# The long reliability loops (kill -9 x 20, full disk, a rank dying).
check-reliability: all
	@set -e; for t in tests/mpi/test_faults.sh tests/mpi/test_reliability*.sh; do echo "== $$t"; bash $$t; done

# ---- mutation testing (CI): each tests/mutants/*.patch, a deliberate physics error, must
# apply to the sources and make the tests of make test named in its Killed-by: line fail
# (tests/mutants/check_mutants.sh; a copy of the checkout, rebuilt per mutant).
.PHONY: check-mutants
check-mutants: deps
	@bash tests/mutants/check_mutants.sh

# ---- which measured claims of docs/ are stale (docs/evidence.md; CI runs it): a claim whose
# sources changed after the commit it was measured at.  Fails on a malformed table only;
# EVIDENCE_ARGS=--strict also on a stale claim.
.PHONY: check-evidence
check-evidence:
	@python3 tests/evidence/stale_claims.py $(EVIDENCE_ARGS)

# ---- the job array through a real SLURM (docs/workflow.md "Testing against a real SLURM"):
# Debian's slurm-wlm and munge (installed when missing) as a one-node cluster in a temporary
# directory; tests/slurm/check-sweep.ini submitted with a 1-minute limit, so every task goes
# through signal, checkpoint and requeue; every point done and bitwise equal to a local run.
# Needs root (slurmd starts the jobs); leaves nothing running.  KEEP=1 keeps the directory.
.PHONY: check-slurm
check-slurm: deps all
	@bash tests/slurm/check_slurm.sh

# ---- ParaView opens the snapshots (docs/hdf5-schema.md "Opening the snapshots in ParaView"):
# a short 2-rank run, its snapshots.xdmf read and a frame rendered by pvpython under xvfb-run,
# both checked against the run's HDF5 files.  Installs Debian's paraview, python3-paraview, xvfb
# and xauth when pvpython or xvfb-run is missing.  PARAVIEW_FRAME=docs/figures/paraview-frame.png
# refreshes the docs' picture; PARAVIEW_OUT=DIR keeps the run, the frame and the log in DIR.
.PHONY: check-paraview
check-paraview: deps all
	@PARAVIEW_OUT='$(PARAVIEW_OUT)' PARAVIEW_FRAME='$(PARAVIEW_FRAME)' bash tests/paraview/check_paraview.sh

# ---- validation against MODEL.md's reference laws (docs/validation.md); not part of make test.
# validate-quick: minutes on 2 cores, pass/fail tolerances; validate: the full tier (about 1.5
# hours on one core, resumable: run it again to continue); validate-mutants: every patch in
# tests/mutants/ must make the quick tier fail. VALIDATE_ARGS e.g. --deadline 20:40.
VALIDATE_OUT ?= validation-out
.PHONY: validate validate-quick validate-mutants
validate-quick: all
	.venv/bin/python tests/validation/validate.py quick --fresh --out $(VALIDATE_OUT)/quick $(VALIDATE_ARGS)

validate: all
	.venv/bin/python tests/validation/validate.py full --out $(VALIDATE_OUT)/full $(VALIDATE_ARGS)

validate-mutants: all
	bash tests/validation/mutants.sh
