# axxb -- the one build.
#   make             library (build/libaxxb.a, build/libaxxb.so), tools, and the check
#                    that the library uses no heap, stdio, clock or rand
#   make test        installs what is missing, then runs every test
#   make demo        the main job on generated data
#   make bench       every benchmark; regenerates docs/RESULTS.md and its figures
#   make embedded    Cortex-M4F and M7 builds with the footprint budget
#   make install     PREFIX=/usr/local (DESTDIR too): library, header, pkg-config file,
#                    the programs (make uninstall removes them); make test-install
#                    checks a program builds against it
#   make clean

CC      ?= cc
PREFIX  ?= /usr/local
BUILD   := build
WARN    := -std=c99 -pedantic -Wall -Wextra -Wconversion -Wshadow -Wdouble-promotion \
           -Werror
CFLAGS  ?= -O2 -g
ALLCFLAGS = $(WARN) -ffp-contract=off $(CFLAGS) -Iinclude
CHECK_CFLAGS = $(shell pkg-config --cflags check 2>/dev/null)
CHECK_LIBS   = $(shell pkg-config --libs check 2>/dev/null)

# The least-squares back end: lapack (default on hosts; src/solve.c) or builtin (no
# dependency, for microcontrollers; src/solve_builtin.c). One interface, internal.h.
AXXB_BACKEND ?= lapack
ifeq ($(AXXB_BACKEND),builtin)
LIB_SRC     := $(filter-out src/solve.c,$(wildcard src/*.c))
LAPACK_LIBS :=
else
LIB_SRC     := $(filter-out src/solve_builtin.c,$(wildcard src/*.c))
LAPACK_LIBS := -llapacke -llapack -lblas
endif
TEST_SRC := $(wildcard tests/check_*.c) tests/testutil.c
APT_PKGS := liblapacke-dev check pkg-config

.PHONY: all lib deps test test-c test-sanitize test-build-guard check-symbols example footprint install \
        uninstall test-install clean
all: lib check-symbols example tools

# tools/tools.mk: the programs of tools/ (axxb, axxb-sim), their tests (test-cli),
# the demo, fuzzing and the CLI benchmark.
include tools/tools.mk
# python/python.mk: the cffi package, its virtual environment (.venv) and pytest
# (test-python).
include python/python.mk
# embedded/embedded.mk: the LAPACK-free back end's tests (test-backends), the Cortex-M
# builds and footprint budget (embedded), the ARM emulation run (test-arm).
include embedded/embedded.mk
# bench/bench.mk: every benchmark and the paper's experiments (bench, bench-quick),
# writing docs/RESULTS.md and docs/figures/.
include bench/bench.mk

# ---- library ------------------------------------------------------------------------
lib: $(BUILD)/libaxxb.a $(BUILD)/libaxxb.so

$(BUILD)/obj/%.o: src/%.c src/internal.h include/axxb.h | $(BUILD)/obj
	$(CC) $(ALLCFLAGS) -fPIC -Isrc -c $< -o $@

$(BUILD)/libaxxb.a: $(LIB_SRC:src/%.c=$(BUILD)/obj/%.o)
	rm -f $@ && ar rcs $@ $^

# The shared library's soname carries the version the structs change with: the major,
# and before 1.0 the minor too (0.2 grew axxb_calib, 0.3 axxb_estimate, 0.4 both, 0.5 rearranged axxb_calib, 0.6 too), so that a
# program linked against one refuses another at load time instead of misreading its
# structs.
VERSION := $(shell sed -n 's/^\#define AXXB_VERSION_STRING "\(.*\)"/\1/p' include/axxb.h)
VERSION_WORDS := $(subst ., ,$(VERSION))
SOVERSION := $(if $(filter 0,$(word 1,$(VERSION_WORDS))),0.$(word 2,$(VERSION_WORDS)),$(word 1,$(VERSION_WORDS)))
$(BUILD)/libaxxb.so: $(LIB_SRC:src/%.c=$(BUILD)/obj/%.o) Makefile
	$(CC) -shared -Wl,-soname,libaxxb.so.$(SOVERSION) -o $@ $(filter %.o,$^) $(LAPACK_LIBS) -lm

# Everything compiled here needs deps' headers: on a fresh machine make bench or make demo
# would fail on lapacke.h. Order-only, so the dpkg check runs but never forces a rebuild.
$(BUILD)/obj $(BUILD)/cap3: | deps
	mkdir -p $@

# The core must not allocate, print, read a clock or draw random numbers.
FORBIDDEN := malloc calloc realloc free printf fprintf sprintf snprintf puts putchar fputs \
             fwrite fopen stdout stderr rand srand random time clock clock_gettime gettimeofday
check-symbols: $(BUILD)/libaxxb.a
	@bad=$$(nm -u $< | awk '{print $$NF}' | grep -xE '$(subst $() ,|,$(strip $(FORBIDDEN)))' | sort -u); \
	if [ -n "$$bad" ]; then echo "libaxxb.a references forbidden symbols: $$bad"; exit 1; fi; \
	echo "check-symbols: libaxxb.a uses no heap, stdio, clock or rand"

# ---- dependencies (a fresh Debian machine, as root) ---------------------------------
# Asked for with the machine's own architecture: once a foreign one's (armhf, make
# test-arm) is installed too, "dpkg -s check" is ambiguous, fails, and every make
# would run apt-get again.
DEB_ARCH := $(shell dpkg --print-architecture 2>/dev/null)
deps:
	@dpkg -s $(if $(DEB_ARCH),$(addsuffix :$(DEB_ARCH),$(APT_PKGS)),$(APT_PKGS)) >/dev/null 2>&1 || { \
	  echo "installing $(APT_PKGS)"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $(APT_PKGS); }

# ---- example --------------------------------------------------------------------------
example: $(BUILD)/example
$(BUILD)/example: examples/synthetic.c $(BUILD)/libaxxb.a
	$(CC) $(ALLCFLAGS) $< -o $@ $(BUILD)/libaxxb.a $(LAPACK_LIBS) -lm

# ---- tests ----------------------------------------------------------------------------
# The Check suites run twice: at the default ring capacity and at capacity 3, so that
# every wrap-around path is exercised.
$(BUILD)/check_default: $(LIB_SRC) $(TEST_SRC) tests/testutil.h src/internal.h include/axxb.h | $(BUILD)/obj
	$(CC) $(ALLCFLAGS) $(CHECK_CFLAGS) -Isrc -Itests $(LIB_SRC) $(TEST_SRC) -o $@ \
	  $(CHECK_LIBS) $(LAPACK_LIBS) -lm

$(BUILD)/check_cap3: $(LIB_SRC) $(TEST_SRC) tests/testutil.h src/internal.h include/axxb.h | $(BUILD)/obj
	$(CC) $(ALLCFLAGS) -DAXXB_RING_CAP=3 $(CHECK_CFLAGS) -Isrc -Itests $(LIB_SRC) $(TEST_SRC) \
	  -o $@ $(CHECK_LIBS) $(LAPACK_LIBS) -lm

test-c: $(BUILD)/check_default $(BUILD)/check_cap3
	$(BUILD)/check_default
	$(BUILD)/check_cap3

# The same suites under AddressSanitizer and UndefinedBehaviorSanitizer, with any
# UB report fatal.
SAN := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
$(BUILD)/check_sanitize: $(LIB_SRC) $(TEST_SRC) tests/testutil.h src/internal.h include/axxb.h | $(BUILD)/obj
	$(CC) $(ALLCFLAGS) -O1 $(SAN) $(CHECK_CFLAGS) -Isrc -Itests $(LIB_SRC) $(TEST_SRC) -o $@ \
	  $(CHECK_LIBS) $(LAPACK_LIBS) -lm

test-sanitize: $(BUILD)/check_sanitize
	ASAN_OPTIONS=detect_leaks=1 $(BUILD)/check_sanitize

test: deps
	$(MAKE) all
	$(MAKE) test-c
	$(MAKE) test-sanitize
	$(BUILD)/example >/dev/null
	$(MAKE) test-install
	$(MAKE) test-build-guard
	$(MAKE) test-backends
	$(MAKE) test-cli
	$(MAKE) test-python

# ---- footprint: struct sizes and the largest stack frames of the library ------------
footprint: $(BUILD)/footprint | $(BUILD)/su
	$(BUILD)/footprint
	@for f in $(LIB_SRC); do \
	  $(CC) $(ALLCFLAGS) -Isrc -fstack-usage -c $$f -o $(BUILD)/su/$$(basename $$f .c).o; done
	@echo "largest stack frames (bytes, -fstack-usage at $(CFLAGS)):"
	@cat $(BUILD)/su/*.su | sort -t'	' -k2 -n -r | head -5 | sed 's/^/  /'

$(BUILD)/footprint: examples/footprint.c include/axxb.h | $(BUILD)/obj
	$(CC) $(ALLCFLAGS) $< -o $@

$(BUILD)/su:
	mkdir -p $@

# ---- install ----------------------------------------------------------------------------
# libaxxb.so.VERSION with its soname and development links, the header, axxb.pc (the
# back end's libraries as Libs.private, so that `pkg-config --static` links the archive)
# and the command-line programs. axxb-detect comes with the Python package (make venv,
# or pip install "./python[detect]").
LIBDIR ?= $(PREFIX)/lib
INCLUDEDIR ?= $(PREFIX)/include
BINDIR ?= $(PREFIX)/bin
install: lib tools
	install -d $(DESTDIR)$(LIBDIR)/pkgconfig $(DESTDIR)$(INCLUDEDIR) $(DESTDIR)$(BINDIR)
	install -m 644 $(BUILD)/libaxxb.a $(DESTDIR)$(LIBDIR)
	install -m 755 $(BUILD)/libaxxb.so $(DESTDIR)$(LIBDIR)/libaxxb.so.$(VERSION)
	ln -sf libaxxb.so.$(VERSION) $(DESTDIR)$(LIBDIR)/libaxxb.so.$(SOVERSION)
	ln -sf libaxxb.so.$(SOVERSION) $(DESTDIR)$(LIBDIR)/libaxxb.so
	install -m 644 include/axxb.h $(DESTDIR)$(INCLUDEDIR)
	install -m 755 $(TOOLS_BIN) $(DESTDIR)$(BINDIR)
	printf '%s\n' 'prefix=$(PREFIX)' 'libdir=$(LIBDIR)' 'includedir=$(INCLUDEDIR)' '' \
	  'Name: axxb' 'Description: online hand-eye calibration (AX = XB)' \
	  'Version: $(VERSION)' 'Cflags: -I$${includedir}' 'Libs: -L$${libdir} -laxxb' \
	  'Libs.private: $(LAPACK_LIBS) -lm' > $(DESTDIR)$(LIBDIR)/pkgconfig/axxb.pc

uninstall:
	rm -f $(DESTDIR)$(LIBDIR)/libaxxb.a $(DESTDIR)$(LIBDIR)/libaxxb.so \
	  $(DESTDIR)$(LIBDIR)/libaxxb.so.$(SOVERSION) $(DESTDIR)$(LIBDIR)/libaxxb.so.$(VERSION) \
	  $(DESTDIR)$(LIBDIR)/pkgconfig/axxb.pc $(DESTDIR)$(INCLUDEDIR)/axxb.h \
	  $(addprefix $(DESTDIR)$(BINDIR)/,$(notdir $(TOOLS_BIN)))

# An install into build/stage, then examples/synthetic.c built from it the way a user
# would (pkg-config only, no path into the checkout), against the shared library and
# statically, and run; and the installed filter run on a generated stream.
STAGE := $(abspath $(BUILD))/stage
# A program built with -DAXXB_NO_CHANGE_WATCH against the library built without it
# must not link (axxb.h, axxb_init): their axxb_calib sizes differ, and axxb_init would
# write past the program's. The object must compile, so the link is what fails.
test-build-guard: $(BUILD)/libaxxb.a
	$(CC) $(ALLCFLAGS) -DAXXB_NO_CHANGE_WATCH -c examples/synthetic.c -o $(BUILD)/guard.o
	! $(CC) $(BUILD)/guard.o -o $(BUILD)/guard $(BUILD)/libaxxb.a $(LAPACK_LIBS) -lm \
	  2> $(BUILD)/guard.err
	grep -q 'axxb_init_no_change_watch' $(BUILD)/guard.err
	$(CC) $(ALLCFLAGS) -c examples/synthetic.c -o $(BUILD)/guard.o
	$(CC) $(BUILD)/guard.o -o $(BUILD)/guard $(BUILD)/libaxxb.a $(LAPACK_LIBS) -lm
	@echo "test-build-guard: a program and library that disagree on AXXB_NO_CHANGE_WATCH fail to link"

test-install:
	rm -rf $(STAGE)
	$(MAKE) --no-print-directory install PREFIX=$(STAGE)
	cd $(BUILD) && $(CC) -std=c99 $(abspath examples/synthetic.c) -o stage-shared \
	  $$(PKG_CONFIG_PATH=$(STAGE)/lib/pkgconfig pkg-config --cflags --libs axxb) -lm
	cd $(BUILD) && $(CC) -std=c99 $(abspath examples/synthetic.c) -o stage-static \
	  $$(PKG_CONFIG_PATH=$(STAGE)/lib/pkgconfig pkg-config --static --cflags --libs axxb | \
	     sed 's/-laxxb/-l:libaxxb.a/')
	LD_LIBRARY_PATH=$(STAGE)/lib $(BUILD)/stage-shared > /dev/null
	$(BUILD)/stage-static > /dev/null
	readelf -d $(BUILD)/stage-shared | grep -q 'NEEDED.*\[libaxxb.so.$(SOVERSION)\]'
	! readelf -d $(BUILD)/stage-static | grep -q 'NEEDED.*libaxxb'
	$(STAGE)/bin/axxb-sim --stations 40 | $(STAGE)/bin/axxb --format text | grep -q 'status ok'
	$(MAKE) --no-print-directory uninstall PREFIX=$(STAGE)
	test -z "$$(find $(STAGE) -type f -o -type l)"
	@echo "test-install: built and ran against $(STAGE) (axxb $(VERSION))"

clean:
	rm -rf $(BUILD)
