# shearcell: build, run and test.  `make run` and `make test` install what is
# missing first (run/install-deps.sh: Debian packages and a local .venv).
CC       := mpicc
PKGS     := hdf5-openmpi fftw3 gsl inih
REVISION := $(shell git describe --always --dirty 2>/dev/null || echo unknown)
OPTFLAGS ?= -O3 -march=native
CFLAGS   := -std=c11 -D_DEFAULT_SOURCE $(OPTFLAGS) -g -Wall -Wextra -Werror -Iinclude $(EXTRA_CFLAGS)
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

.PHONY: all deps run test test-unit test-mpi test-python clean
all: bin/shearcell bin/shearcell-post

deps:
	@bash run/install-deps.sh

$(BUILD)/obj/%.o: src/%.c $(wildcard include/*.h) | $(BUILD)/obj
	$(CC) $(CFLAGS) $(PKG_CFLAGS) -c $< -o $@

# only the provenance file sees the revision, so a commit does not rebuild everything
$(BUILD)/obj/timeseries_io.o: EXTRA_CFLAGS += -DSHEARCELL_REVISION='"$(REVISION)"'
$(BUILD)/obj/timeseries_io.o: $(BUILD)/revision.stamp
$(BUILD)/revision.stamp: FORCE | $(BUILD)/obj
	@echo '$(REVISION)' | cmp -s - $@ || echo '$(REVISION)' > $@
FORCE:

$(BUILD)/libshearcell.a: $(LIB_OBJ)
	ar rcs $@ $^

bin/shearcell: $(BUILD)/obj/main.o $(BUILD)/libshearcell.a | bin
	$(CC) $(CFLAGS) -o $@ $^ $(PKG_LIBS)

bin/shearcell-post: | bin
	@printf '#!/bin/sh\n# launcher for the post-processing package in post/\nhere=$$(cd "$$(dirname "$$0")/.." && pwd)\nPYTHONPATH="$$here/post$${PYTHONPATH:+:$$PYTHONPATH}" exec "$$here/.venv/bin/python" -m shearcell_post "$$@"\n' > $@
	@chmod +x $@

$(BUILD)/tests/%: tests/unit/%.c tests/unit/test_support.h $(BUILD)/libshearcell.a | $(BUILD)/tests
	$(CC) $(CFLAGS) $(PKG_CFLAGS) -Itests/unit -o $@ $< $(BUILD)/libshearcell.a $(PKG_LIBS) -lcmocka

$(BUILD)/tests/mpi_%: tests/mpi/mpi_%.c $(BUILD)/libshearcell.a | $(BUILD)/tests
	$(CC) $(CFLAGS) $(PKG_CFLAGS) -o $@ $< $(BUILD)/libshearcell.a $(PKG_LIBS)

$(BUILD)/obj $(BUILD)/tests bin:
	@mkdir -p $@

# The built-in default scene on $(NP) ranks, then its averaged observables and a figure.
RUN_DIR ?= shearcell-out
run: deps all
	$(MPIRUN) -np $(NP) bin/shearcell --set output.dir=$(RUN_DIR) $(RUN_ARGS)
	bin/shearcell-post summary $(RUN_DIR)
	bin/shearcell-post plot $(RUN_DIR) -o $(RUN_DIR)/figures

test: deps
	@$(MAKE) --no-print-directory all $(TEST_BIN)
	@bash tests/run_all.sh

test-unit: all $(TEST_BIN)
	@bash tests/run_all.sh unit

test-mpi: all $(TEST_BIN)
	@bash tests/run_all.sh mpi

test-python: all
	@bash tests/run_all.sh python

clean:
	rm -rf $(BUILD) bin
