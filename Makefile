# rectcal: one plain Makefile.
#
#   make                 build/rectcal, build/rectcald, build/librectcal.{a,so}, build/rectcal.pc
#   make check           the test suite (CMocka units, CLI and end-to-end scripts)
#   make check-slow      the long Monte Carlo runs
#   make check-rates     the chance rates behind the thresholds (20 min; not in CI)
#   make bench           benchmarks (median times, workspace sizes)
#   make demo            calibrate from a bundled recorded set, no camera needed
#   make cross           firmware builds of lib/ under build/<target>/
#   make cross-check     imports, size budget, stack, firmware test under qemu
#   make install         under $(DESTDIR)$(PREFIX) (SBINDIR, SYSTEMDDIR, SYSCONFDIR... too)
#   make SANITIZE=1 ...  everything with ASan and UBSan, under build/san/
#   make check-valgrind  the unit tests under valgrind (errors and leaks fail)
#   make fuzz            libFuzzer harnesses (clang) under build/fuzz/
#   make fuzz-run        each harness for FUZZ_SECONDS (60) on its corpus
#   make coverage        the suite with gcov under build/cov/, then the report
#   make lint            cppcheck over lib/, daemon/ and tools/ (any finding fails)
#                        of status codes and error paths no test reaches
#
# Honours CC, CXX, CFLAGS, CXXFLAGS, CPPFLAGS, LDFLAGS, PREFIX, DESTDIR.

PREFIX ?= /usr/local
BINDIR ?= $(PREFIX)/bin
SBINDIR ?= $(PREFIX)/sbin
LIBDIR ?= $(PREFIX)/lib
INCLUDEDIR ?= $(PREFIX)/include
MANDIR ?= $(PREFIX)/share/man
SYSTEMDDIR ?= $(PREFIX)/lib/systemd/system
SYSUSERSDIR ?= $(PREFIX)/lib/sysusers.d
SYSCONFDIR ?= $(PREFIX)/etc
PKG_CONFIG ?= pkg-config

VERSION := 0.2.0
SOMAJOR := 1

CFLAGS ?= -O2 -g
CXXFLAGS ?= -O2 -g
WARN := -std=c99 -pedantic -Wall -Wextra
CXXWARN := -std=c++17 -Wall -Wextra
DEPFLAGS = -MMD -MP

SANITIZE ?= 0
ifeq ($(SANITIZE),1)
BUILD ?= build/san
SANFLAGS := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
else
BUILD ?= build
SANFLAGS :=
endif

# lib/ is C99 + libm: no POSIX, no stdio. -ffp-contract=off keeps host and
# firmware arithmetic identical (no fused multiply-add behind our back).
LIB_CPPFLAGS := -Iinclude
LIB_CFLAGS := $(WARN) -fPIC -ffp-contract=off $(SANFLAGS)
# Host programs may use POSIX.
HOST_CPPFLAGS := -Iinclude -Itools/common -D_POSIX_C_SOURCE=200809L
HOST_CFLAGS := $(WARN) $(SANFLAGS)

PNG_LIBS := $(shell $(PKG_CONFIG) --libs libpng 2>/dev/null || echo -lpng)
JPEG_LIBS := -ljpeg
CMOCKA_LIBS := $(shell $(PKG_CONFIG) --libs cmocka 2>/dev/null || echo -lcmocka)
GSL_LIBS := $(shell $(PKG_CONFIG) --libs gsl 2>/dev/null || echo -lgsl -lgslcblas)
OPENCV_CFLAGS := $(shell $(PKG_CONFIG) --cflags opencv4 2>/dev/null)
OPENCV_LIBS := $(shell $(PKG_CONFIG) --libs opencv4 2>/dev/null)
YAML_LIBS := $(shell $(PKG_CONFIG) --libs yaml-0.1 2>/dev/null || echo -lyaml)
APRILTAG_LIBS := $(shell $(PKG_CONFIG) --libs apriltag 2>/dev/null || echo -lapriltag)
# libcamera is optional: its C++ shim (daemon/libcamera_shim.cpp) is built
# when pkg-config finds it, and linked only into programs that use it.
LIBCAMERA_CFLAGS := $(shell $(PKG_CONFIG) --cflags libcamera 2>/dev/null)
LIBCAMERA_LIBS := $(shell $(PKG_CONFIG) --libs libcamera 2>/dev/null)
ifneq ($(LIBCAMERA_LIBS),)
LIBCAMERA_OBJ := $(BUILD)/obj/daemon/libcamera_shim.o
LIBCAMERA_LINK := -Wl,--push-state,--as-needed $(LIBCAMERA_LIBS) -lstdc++ -Wl,--pop-state
endif

# ---- sources --------------------------------------------------------------
LIB_SRC := $(sort $(wildcard lib/*.c))
COMMON_SRC := $(sort $(wildcard tools/common/*.c))
TOOL_SRC := $(sort $(wildcard tools/*.c))
DAEMON_SRC := $(sort $(wildcard daemon/*.c))
TEST_SRC := $(sort $(wildcard tests/unit/test_*.c))
CVTEST_SRC := $(sort $(wildcard tests/cv/test_*.cpp))
SLOW_SRC := $(sort $(wildcard tests/slow/slow_*.c))
RATES_SRC := $(sort $(wildcard tests/slow/rates_*.c))
BENCH_SRC := $(sort $(wildcard tools/bench/bench_*.c))
BENCH_CXX_SRC := $(sort $(wildcard tools/bench/bench_*.cpp))
# Fuzz harnesses (see "fuzzing" below); the detector's once it is in lib/.
FUZZ_DIR := build/fuzz
FUZZ_SRC := $(sort $(wildcard tests/fuzz/fuzz_*.c))
ifeq ($(wildcard lib/detect*.c),)
FUZZ_SRC := $(filter-out tests/fuzz/fuzz_detect.c,$(FUZZ_SRC))
endif
FUZZ_NAMES := $(FUZZ_SRC:tests/fuzz/%.c=%)
FUZZ_BIN := $(FUZZ_NAMES:%=$(FUZZ_DIR)/%)
FUZZ_REPLAY_BIN := $(FUZZ_NAMES:%=$(BUILD)/replay/%)

LIB_OBJ := $(LIB_SRC:%.c=$(BUILD)/obj/%.o)
COMMON_OBJ := $(COMMON_SRC:%.c=$(BUILD)/obj/%.o)
TOOL_OBJ := $(TOOL_SRC:%.c=$(BUILD)/obj/%.o)
DAEMON_OBJ := $(DAEMON_SRC:%.c=$(BUILD)/obj/%.o) $(LIBCAMERA_OBJ)
# Everything of the daemon but main() also goes into an archive the unit
# tests link, so they can test its modules (config, session, capture...).
DAEMON_LIB_OBJ := $(filter-out $(BUILD)/obj/daemon/main.o,$(DAEMON_OBJ))
TEST_BIN := $(TEST_SRC:tests/unit/%.c=$(BUILD)/tests/%)
CVTEST_BIN := $(CVTEST_SRC:tests/cv/%.cpp=$(BUILD)/tests/%)
SLOW_BIN := $(SLOW_SRC:tests/slow/%.c=$(BUILD)/slow/%)
RATES_BIN := $(RATES_SRC:tests/slow/%.c=$(BUILD)/rates/%)
BENCH_BIN := $(BENCH_SRC:tools/bench/%.c=$(BUILD)/%) $(BENCH_CXX_SRC:tools/bench/%.cpp=$(BUILD)/%)

STATIC_LIB := $(BUILD)/librectcal.a
SHARED_LIB := $(BUILD)/librectcal.so
COMMON_LIB := $(BUILD)/librectcal-common.a
DAEMON_LIB := $(BUILD)/librectcald.a
TOOL_BIN := $(BUILD)/rectcal
DAEMON_BIN := $(BUILD)/rectcald
PC_FILE := $(BUILD)/rectcal.pc

HOST_LIBS := $(COMMON_LIB) $(STATIC_LIB) $(PNG_LIBS) $(JPEG_LIBS) -lm
TEST_LIBS := $(DAEMON_LIB) $(HOST_LIBS) $(CMOCKA_LIBS) $(GSL_LIBS) $(YAML_LIBS) $(LIBCAMERA_LINK)

ALL := $(STATIC_LIB) $(SHARED_LIB) $(PC_FILE)
ifneq ($(TOOL_SRC),)
ALL += $(TOOL_BIN)
endif
ifneq ($(wildcard daemon/main.c),)
ALL += $(DAEMON_BIN)
endif

.PHONY: all check check-slow check-rates bench demo cross cross-check size-budget install uninstall clean tests
.PHONY: check-valgrind fuzz fuzz-run fuzz-merge coverage lint
all: $(ALL)

# ---- compile rules ---------------------------------------------------------
$(BUILD)/obj/lib/%.o: lib/%.c
	@mkdir -p $(@D)
	$(CC) $(LIB_CPPFLAGS) $(CPPFLAGS) $(LIB_CFLAGS) $(CFLAGS) $(DEPFLAGS) -c $< -o $@

$(BUILD)/obj/%.o: %.c
	@mkdir -p $(@D)
	$(CC) $(HOST_CPPFLAGS) $(CPPFLAGS) $(HOST_CFLAGS) $(CFLAGS) $(DEPFLAGS) -c $< -o $@

$(BUILD)/obj/%.o: %.cpp
	@mkdir -p $(@D)
	$(CXX) $(HOST_CPPFLAGS) $(OPENCV_CFLAGS) $(CPPFLAGS) $(CXXWARN) $(SANFLAGS) $(CXXFLAGS) $(DEPFLAGS) -c $< -o $@

$(BUILD)/obj/daemon/libcamera_shim.o: daemon/libcamera_shim.cpp
	@mkdir -p $(@D)
	$(CXX) $(HOST_CPPFLAGS) -DRECTCAL_HAVE_LIBCAMERA $(LIBCAMERA_CFLAGS) $(CPPFLAGS) $(CXXWARN) \
	  $(SANFLAGS) $(CXXFLAGS) $(DEPFLAGS) -c $< -o $@

# The C adapter over the shim knows whether the shim is there.
ifneq ($(LIBCAMERA_OBJ),)
$(BUILD)/obj/daemon/libcamera.o: HOST_CPPFLAGS += -DRECTCAL_HAVE_LIBCAMERA
endif

# ---- the library -----------------------------------------------------------
$(STATIC_LIB): $(LIB_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	$(AR) rcs $@ $^

# The shared library exports the public API only (include/rectcal/*.h):
# the version script lib/librectcal.map lists it, everything else is local.
# The archive and the objects are not affected.
LIB_MAP := lib/librectcal.map
$(SHARED_LIB): $(LIB_OBJ) $(LIB_MAP)
	@mkdir -p $(@D)
	$(CC) -shared -Wl,-soname,librectcal.so.$(SOMAJOR) -Wl,--version-script=$(LIB_MAP) $(SANFLAGS) \
	  $(LDFLAGS) -o $@ $(LIB_OBJ) -lm

# rectcal.pc's lines; make install writes them again with its own PREFIX.
PC_LINES = 'prefix=$(PREFIX)' 'libdir=$(LIBDIR)' 'includedir=$(INCLUDEDIR)' '' \
  'Name: rectcal' 'Description: camera self-calibration from views of a rectangle' \
  'Version: $(VERSION)' 'Libs: -L$${libdir} -lrectcal' 'Libs.private: -lm' \
  'Cflags: -I$${includedir}'
$(PC_FILE): Makefile
	@mkdir -p $(@D)
	printf '%s\n' $(PC_LINES) > $@

$(COMMON_LIB): $(COMMON_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	$(AR) rcs $@ $^

$(DAEMON_LIB): $(DAEMON_LIB_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	$(AR) rcs $@ $^

# ---- programs --------------------------------------------------------------
$(TOOL_BIN): $(TOOL_OBJ) $(COMMON_LIB) $(STATIC_LIB)
	$(CC) $(SANFLAGS) $(LDFLAGS) -o $@ $(TOOL_OBJ) $(HOST_LIBS)

$(DAEMON_BIN): $(DAEMON_OBJ) $(COMMON_LIB) $(STATIC_LIB)
	$(CC) $(SANFLAGS) $(LDFLAGS) -o $@ $(DAEMON_OBJ) $(HOST_LIBS) $(LIBCAMERA_LINK)

# ---- tests -----------------------------------------------------------------
# TEST_WRAP_<name>: the functions a unit test replaces with -Wl,--wrap for
# the daemon's objects it links (its own __wrap_f calls the real __real_f
# unless a failure is armed): test_daemon_inject fails syscalls that no
# file system or descriptor limit makes fail, and the library's workspace
# set-up, one call at a time.
comma := ,
# (poll's fortified form __poll_chk, and fcntl64, which glibc calls for
# fcntl with 64-bit offsets, are wrapped too, so the test holds whatever
# the CFLAGS and the target.)
TEST_WRAP_test_daemon_inject := fcntl fcntl64 unlink chmod listen poll __poll_chk \
  rectcal_detector_init rectcal_calib_init
# test_stranger scripts what the check for a view from elsewhere (lib/views.c)
# gets back from its two calls into calib.c.
TEST_WRAP_test_stranger := rectcal_calib_solve_all rectcal_calib_check_view
# test_joining answers the joining's refined starts (lib/views.c) ambiguous.
TEST_WRAP_test_joining := rectcal_cand_solve_views
# A test of the rectcal tool's own modules links their objects
# (TEST_OBJ_test_x, also its prerequisites).
TEST_OBJ_test_solve_cli := $(BUILD)/obj/tools/solve_cli.o $(BUILD)/obj/tools/cli.o
$(BUILD)/tests/test_solve_cli: $(TEST_OBJ_test_solve_cli)
$(BUILD)/tests/%: tests/unit/%.c $(DAEMON_LIB) $(COMMON_LIB) $(STATIC_LIB)
	@mkdir -p $(@D)
	$(CC) $(HOST_CPPFLAGS) -Itests -Idaemon $(CPPFLAGS) $(HOST_CFLAGS) $(CFLAGS) $(DEPFLAGS) $(LDFLAGS) \
	  $(patsubst %,-Wl$(comma)--wrap=%,$(TEST_WRAP_$*)) -o $@ $< $(TEST_OBJ_$*) $(TEST_LIBS)

# The daemon without libcamera as well, whether or not this build has it:
# its libcamera adapter compiled without the shim (NOLC_DIR), linked with
# the other daemon objects into NOLC_DIR/rectcald (tests/cli/daemon_replay.sh
# runs it: --libcamera is refused, said, status 7) and with test_libcamera.c
# into test_libcamera_without (the adapter's open says so). make coverage
# merges the counts of both builds of libcamera.c (tools/coverage.sh).
NOLC_DIR := $(BUILD)/nolibcamera
NOLC_LIBCAMERA_OBJ := $(NOLC_DIR)/obj/daemon/libcamera.o
NOLC_DAEMON_OBJ := $(filter-out $(BUILD)/obj/daemon/libcamera.o $(LIBCAMERA_OBJ),$(DAEMON_OBJ)) \
  $(NOLC_LIBCAMERA_OBJ)
NOLC_DAEMON_BIN := $(NOLC_DIR)/rectcald
NOLC_TEST_BIN := $(BUILD)/tests/test_libcamera_without

$(NOLC_LIBCAMERA_OBJ): daemon/libcamera.c
	@mkdir -p $(@D)
	$(CC) $(HOST_CPPFLAGS) $(CPPFLAGS) $(HOST_CFLAGS) $(CFLAGS) $(DEPFLAGS) -c $< -o $@

$(NOLC_DAEMON_BIN): $(NOLC_DAEMON_OBJ) $(COMMON_LIB) $(STATIC_LIB)
	$(CC) $(SANFLAGS) $(LDFLAGS) -o $@ $(NOLC_DAEMON_OBJ) $(HOST_LIBS)

$(NOLC_TEST_BIN): tests/unit/test_libcamera.c $(NOLC_LIBCAMERA_OBJ) $(DAEMON_LIB) $(COMMON_LIB) \
  $(STATIC_LIB)
	@mkdir -p $(@D)
	$(CC) $(HOST_CPPFLAGS) -Itests -Idaemon $(CPPFLAGS) $(HOST_CFLAGS) $(CFLAGS) $(DEPFLAGS) $(LDFLAGS) \
	  -o $@ $< $(NOLC_LIBCAMERA_OBJ) $(DAEMON_LIB) $(HOST_LIBS) $(CMOCKA_LIBS)

$(BUILD)/tests/%: $(BUILD)/obj/tests/cv/%.o $(COMMON_LIB) $(STATIC_LIB)
	@mkdir -p $(@D)
	$(CXX) $(SANFLAGS) $(LDFLAGS) -o $@ $< $(HOST_LIBS) $(OPENCV_LIBS) $(YAML_LIBS)

$(BUILD)/slow/%: tests/slow/%.c $(DAEMON_LIB) $(COMMON_LIB) $(STATIC_LIB)
	@mkdir -p $(@D)
	$(CC) $(HOST_CPPFLAGS) -Itests -Idaemon $(CPPFLAGS) $(HOST_CFLAGS) $(CFLAGS) $(DEPFLAGS) $(LDFLAGS) \
	  -o $@ $< $(TEST_LIBS)

$(BUILD)/rates/%: tests/slow/%.c $(DAEMON_LIB) $(COMMON_LIB) $(STATIC_LIB)
	@mkdir -p $(@D)
	$(CC) $(HOST_CPPFLAGS) -Itests -Idaemon $(CPPFLAGS) $(HOST_CFLAGS) $(CFLAGS) $(DEPFLAGS) $(LDFLAGS) \
	  -o $@ $< $(TEST_LIBS)

# The fake camera (tests/fakecam): an LD_PRELOAD interposer with its own
# PIC build of what it needs (the fake driver, the daemon's format table and
# replay backend, the image reader), never with sanitizers (a preloaded
# library cannot come before their runtime: README.md, "The fake camera");
# capstream streams through the real V4L2 backend under it.
FAKECAM_SO := $(BUILD)/fakecam.so
FAKECAM_SRC := tests/fakecam/fakecam.c tests/fakecam/fakedev.c daemon/convert.c daemon/replay.c \
  tools/common/image.c
CAPSTREAM := $(BUILD)/capstream

$(FAKECAM_SO): $(FAKECAM_SRC) tests/fakecam/fakedev.h daemon/capture.h tools/common/image.h
	@mkdir -p $(@D)
	$(CC) $(HOST_CPPFLAGS) $(CPPFLAGS) $(WARN) -fPIC -shared $(CFLAGS) $(LDFLAGS) -o $@ \
	  $(FAKECAM_SRC) $(PNG_LIBS) $(JPEG_LIBS) -ldl -lpthread

$(CAPSTREAM): tests/fakecam/capstream.c $(DAEMON_LIB) $(COMMON_LIB) $(STATIC_LIB)
	@mkdir -p $(@D)
	$(CC) $(HOST_CPPFLAGS) $(CPPFLAGS) $(HOST_CFLAGS) $(CFLAGS) $(DEPFLAGS) $(LDFLAGS) \
	  -o $@ $< $(DAEMON_LIB) $(HOST_LIBS) $(LIBCAMERA_LINK)

# File-system faults for the daemon's end-to-end tests (tests/fsfault):
# fsync fails or stalls under a directory; LD_PRELOAD, so no sanitizers.
FSFAULT_SO := $(BUILD)/fsfault.so
$(FSFAULT_SO): tests/fsfault/fsfault.c
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(WARN) -fPIC -shared $(CFLAGS) $(LDFLAGS) -o $@ $< -ldl

# The fuzz harnesses without libFuzzer (tests/fuzz/replay.c), built like
# the unit tests: tests/cli/fuzz_corpus.sh runs every committed input.
$(BUILD)/replay/fuzz_%: tests/fuzz/fuzz_%.c tests/fuzz/replay.c tests/fuzz/fuzz.h $(DAEMON_LIB) \
  $(COMMON_LIB) $(STATIC_LIB)
	@mkdir -p $(@D)
	$(CC) $(HOST_CPPFLAGS) -Itests/fuzz -Idaemon $(CPPFLAGS) $(HOST_CFLAGS) $(CFLAGS) $(DEPFLAGS) \
	  $(LDFLAGS) -o $@ $< tests/fuzz/replay.c $(DAEMON_LIB) $(HOST_LIBS) $(LIBCAMERA_LINK)

tests: all $(TEST_BIN) $(CVTEST_BIN) $(FAKECAM_SO) $(CAPSTREAM) $(FSFAULT_SO) $(FUZZ_REPLAY_BIN) \
  $(NOLC_DAEMON_BIN) $(NOLC_TEST_BIN)

# The dependency check runs first: it installs missing Debian packages as
# root, or names them and stops.
# With SANITIZE=1 every process of the suite, the rectcal and rectcald
# processes the CLI scripts start included, writes its ASan/LSan/UBSan
# report into $(BUILD)/sanitizer-logs/, and any report fails the check:
# a script expecting "some non-zero exit" cannot mistake one for a pass.
SAN_LOGS := $(CURDIR)/$(BUILD)/sanitizer-logs
ifeq ($(SANITIZE),1)
SAN_ENV := ASAN_OPTIONS="log_path=$(SAN_LOGS)/asan$${ASAN_OPTIONS:+:$$ASAN_OPTIONS}" \
  UBSAN_OPTIONS="log_path=$(SAN_LOGS)/ubsan:print_stacktrace=1$${UBSAN_OPTIONS:+:$$UBSAN_OPTIONS}"
endif

check:
	@sh tools/deps.sh test
	@$(MAKE) --no-print-directory tests
	@rm -rf $(SAN_LOGS) && mkdir -p $(SAN_LOGS)
	BUILD=$(BUILD) $(SAN_ENV) sh tests/run.sh $(BUILD)/tests tests/cli; rc=$$?; \
	  if [ -n "$$(ls $(SAN_LOGS))" ]; then \
	    echo "check: sanitizer reports (a process crashed, leaked or hit undefined behaviour):"; \
	    for f in $(SAN_LOGS)/*; do echo "== $$f"; head -n 30 "$$f"; done; exit 1; fi; exit $$rc

check-slow:
	@sh tools/deps.sh test
	@$(MAKE) --no-print-directory all $(SLOW_BIN)
	BUILD=$(BUILD) sh tests/run.sh $(BUILD)/slow

# The chance rates behind the library's thresholds (tests/slow/rates_*.c):
# tens of thousands of solves each, about 20 minutes; not part of CI.
check-rates:
	@sh tools/deps.sh test
	@$(MAKE) --no-print-directory all $(RATES_BIN)
	@set -e; for t in $(RATES_BIN); do echo "== $$t"; $$t; done

# The unit tests under valgrind (tests/valgrind.sh, two at a time;
# tests/valgrind.supp says what is suppressed and why). Not with
# SANITIZE=1: the two do not mix.
VALGRIND ?= valgrind
VALGRIND_FLAGS := --error-exitcode=99 --leak-check=full --show-leak-kinds=definite,indirect,possible \
  --errors-for-leak-kinds=definite,indirect,possible --suppressions=$(CURDIR)/tests/valgrind.supp \
  --gen-suppressions=all --num-callers=30 --child-silent-after-fork=yes
check-valgrind:
	@sh tools/deps.sh reliability
	@[ "$(SANITIZE)" != 1 ] || { echo "check-valgrind: not with SANITIZE=1" >&2; exit 2; }
	@command -v $(VALGRIND) >/dev/null || { echo "check-valgrind: no valgrind (sh tools/deps.sh all)" >&2; exit 1; }
	@$(MAKE) --no-print-directory $(TEST_BIN) $(CVTEST_BIN) $(NOLC_TEST_BIN)
	BUILD=$(BUILD) VALGRIND="$(VALGRIND)" VALGRIND_FLAGS="$(VALGRIND_FLAGS)" sh tests/valgrind.sh $(BUILD)/tests

# ---- fuzzing ---------------------------------------------------------------
# libFuzzer harnesses (tests/fuzz/fuzz_*.c, tests/fuzz/README.md) built with
# clang, ASan and UBSan under build/fuzz/, from their own instrumented
# objects of lib/, tools/common/ and the daemon's parsers. The detector's
# harness joins once lib/detect*.c exists. make fuzz-run runs each harness
# for FUZZ_SECONDS on its committed corpus plus build/fuzz/corpus/<name>
# (new inputs go there, never into tests/); a crash leaves its input in
# build/fuzz/artifacts/ and fails.
FUZZ_CC ?= clang
FUZZ_CFLAGS ?= -O1 -g
FUZZ_SECONDS ?= 60
FUZZ_SAN := -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer
FUZZ_OBJ := $(LIB_SRC:%.c=$(FUZZ_DIR)/obj/%.o) $(COMMON_SRC:%.c=$(FUZZ_DIR)/obj/%.o) \
  $(patsubst %,$(FUZZ_DIR)/obj/daemon/%.o,config convert dlog)

$(FUZZ_DIR)/obj/lib/%.o: lib/%.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(LIB_CPPFLAGS) $(WARN) -ffp-contract=off $(FUZZ_SAN) -fsanitize=fuzzer-no-link \
	  $(FUZZ_CFLAGS) $(DEPFLAGS) -c $< -o $@

$(FUZZ_DIR)/obj/%.o: %.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(HOST_CPPFLAGS) $(WARN) $(FUZZ_SAN) -fsanitize=fuzzer-no-link $(FUZZ_CFLAGS) \
	  $(DEPFLAGS) -c $< -o $@

$(FUZZ_DIR)/librectcal-fuzz.a: $(FUZZ_OBJ)
	rm -f $@
	$(AR) rcs $@ $^

$(FUZZ_DIR)/fuzz_%: tests/fuzz/fuzz_%.c tests/fuzz/fuzz.h $(FUZZ_DIR)/librectcal-fuzz.a
	$(FUZZ_CC) $(HOST_CPPFLAGS) -Itests/fuzz -Idaemon $(WARN) $(FUZZ_SAN) -fsanitize=fuzzer \
	  $(FUZZ_CFLAGS) $(DEPFLAGS) -o $@ $< $(FUZZ_DIR)/librectcal-fuzz.a $(PNG_LIBS) $(JPEG_LIBS) -lm

fuzz:
	@sh tools/deps.sh reliability
	@command -v $(FUZZ_CC) >/dev/null || { echo "fuzz: no $(FUZZ_CC) (sh tools/deps.sh all)" >&2; exit 1; }
	@$(MAKE) --no-print-directory $(FUZZ_BIN)

fuzz-run: fuzz
	FUZZ_DIR=$(FUZZ_DIR) FUZZ_SECONDS=$(FUZZ_SECONDS) sh tests/fuzz/run.sh $(FUZZ_NAMES)

# Folds what fuzz-run found into the committed corpora, minimised (review
# the new files before committing them).
fuzz-merge: fuzz
	FUZZ_DIR=$(FUZZ_DIR) sh tests/fuzz/run.sh --merge $(FUZZ_NAMES)

# ---- static analysis ---------------------------------------------------------
# cppcheck's bug checks (warning, performance, portability; not style) over
# the C sources of the library, the daemon and the tools; any finding fails.
# Its false positives are suppressed at their lines (/* cppcheck-suppress id */,
# each with why), never by file, so a new finding anywhere is seen.
# The tests are left out: cppcheck cannot see that CMocka's asserts do not
# return, and reports every pointer checked by one.
LINT_SRC := $(sort $(wildcard lib/*.c daemon/*.c tools/*.c tools/common/*.c tools/firmware/*.c))
lint:
	@sh tools/deps.sh reliability
	cppcheck --std=c99 --enable=warning,performance,portability --inline-suppr --quiet \
	  --error-exitcode=1 \
	  -Iinclude -Ilib -Itools/common -Idaemon $(LINT_SRC)

# ---- coverage ----------------------------------------------------------------
# The whole suite (make check) built with gcc --coverage under build/cov/,
# then tools/coverage.sh: line coverage per file, every status code of
# RECTCAL_STATUS_LIST with the lines that return it and whether a test ran
# them, and the daemon's error paths that no test reaches. RECTCAL_COVERAGE
# lets a test write the counts of the child processes it kills (test_daemon_faults).
COV_DIR := build/cov
# A test that fails in this build fails the target, after the report is out.
coverage:
	-@rm -f $$(find $(COV_DIR) -name '*.gcda' 2>/dev/null)
	@rc=0; $(MAKE) --no-print-directory BUILD=$(COV_DIR) SANITIZE=0 \
	  CFLAGS="-O0 -g --coverage -DRECTCAL_COVERAGE" CXXFLAGS="-O0 -g" LDFLAGS="--coverage" \
	  check || rc=$$?; \
	sh tools/coverage.sh $(COV_DIR) || exit $$?; \
	if [ $$rc -ne 0 ]; then echo "coverage: make check failed in $(COV_DIR) (above)" >&2; fi; \
	exit $$rc

# ---- benchmarks and demo ---------------------------------------------------
$(BUILD)/bench_%: tools/bench/bench_%.c $(DAEMON_LIB) $(COMMON_LIB) $(STATIC_LIB)
	@mkdir -p $(@D)
	$(CC) $(HOST_CPPFLAGS) $(CPPFLAGS) $(HOST_CFLAGS) $(CFLAGS) $(DEPFLAGS) $(LDFLAGS) \
	  -o $@ $< $(DAEMON_LIB) $(HOST_LIBS) $(LIBCAMERA_LINK)

# C++ benchmarks compare with OpenCV and AprilTag (tools/deps.sh TEST_PKGS).
$(BUILD)/bench_%: tools/bench/bench_%.cpp $(COMMON_LIB) $(STATIC_LIB)
	@mkdir -p $(@D)
	$(CXX) $(HOST_CPPFLAGS) $(OPENCV_CFLAGS) $(CPPFLAGS) $(CXXWARN) $(CXXFLAGS) $(DEPFLAGS) \
	  $(LDFLAGS) -o $@ $< $(HOST_LIBS) $(OPENCV_LIBS) $(APRILTAG_LIBS)

bench: all $(BENCH_BIN) $(FAKECAM_SO)
	@for b in $(BENCH_BIN); do echo "== $$b"; $$b || exit 1; done

demo:
	@sh tools/deps.sh build
	@$(MAKE) --no-print-directory all
	sh tools/demo.sh $(BUILD)

# ---- firmware builds: make cross, make cross-check ---------------------------
# lib/ for Cortex-M7 (double-precision FPU), Cortex-M4F (single-precision FPU,
# doubles in software), Cortex-M33 (ARMv8-M with a single-precision FPU, so
# doubles in software too; built and checked, not run under qemu)
# and, when its compiler is installed, RV64GC. Tools are
# variables, never CC: e.g. make cross CROSS_PREFIX_ARM=/opt/gcc-arm/bin/arm-none-eabi-
# README "Linking into firmware" explains the flags; tools/firmware/ holds the
# board support (startup, linker scripts, semihosting) and the checks.
CROSS_PREFIX_ARM ?= arm-none-eabi-
CROSS_PREFIX_RV64 ?= riscv64-unknown-elf-
CROSS_CC_M7 ?= $(CROSS_PREFIX_ARM)gcc
CROSS_CC_M4 ?= $(CROSS_PREFIX_ARM)gcc
CROSS_CC_M33 ?= $(CROSS_PREFIX_ARM)gcc
CROSS_CC_RV64 ?= $(CROSS_PREFIX_RV64)gcc
CROSS_CFLAGS ?= -O2 -g
QEMU_ARM ?= qemu-system-arm
# Debian's riscv64-unknown-elf-gcc ships no C library or libm: lib/ is
# compiled against newlib's target-neutral headers and archived, not linked;
# cross-check lists the libm and string symbols it imports, which the
# integrator's C library provides (e.g. Debian's picolibc-riscv64-unknown-elf).
RV64_SYSINC ?= /usr/include/newlib

CROSS_ARCH_cortex-m7 := -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb
CROSS_ARCH_cortex-m4 := -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -mthumb
CROSS_ARCH_cortex-m33 := -mcpu=cortex-m33 -mfpu=fpv5-sp-d16 -mfloat-abi=hard -mthumb
CROSS_ARCH_riscv64 := -march=rv64imafdc -mabi=lp64d -mcmodel=medany -isystem $(RV64_SYSINC)
CROSS_CC_cortex-m7 = $(CROSS_CC_M7)
CROSS_CC_cortex-m4 = $(CROSS_CC_M4)
CROSS_CC_cortex-m33 = $(CROSS_CC_M33)
CROSS_CC_riscv64 = $(CROSS_CC_RV64)
CROSS_BIN_cortex-m7 = $(CROSS_PREFIX_ARM)
CROSS_BIN_cortex-m4 = $(CROSS_PREFIX_ARM)
CROSS_BIN_cortex-m33 = $(CROSS_PREFIX_ARM)
CROSS_BIN_riscv64 = $(CROSS_PREFIX_RV64)
# qemu boards for the firmware test: AN500 is a Cortex-M7, AN386 a Cortex-M4.
FW_BOARD_cortex-m7 := mps2-an500
FW_BOARD_cortex-m4 := mps2-an386
# Warnings are errors here: warning-clean is checked, not hoped for.
# -fstack-usage and -fcallgraph-info feed the stack report.
CROSS_LIB_FLAGS := $(WARN) -Werror -ffp-contract=off -ffunction-sections -fdata-sections \
  -fstack-usage -fcallgraph-info=su
# CROSS_ARM: the cores with a qemu board (the firmware test runs there);
# CROSS_ARM_LIB: the library built and checked (imports, globals, size,
# stack) but not run.
CROSS_ARM := cortex-m7 cortex-m4
CROSS_ARM_LIB := cortex-m33
CROSS_TARGETS := $(CROSS_ARM) $(CROSS_ARM_LIB) $(if $(shell command -v $(CROSS_CC_RV64) 2>/dev/null),riscv64)

FW_DIR := $(BUILD)/firmware
FW_TEST_SRC := tests/firmware/fw_test.c tests/firmware/fw_synth.c tools/common/scene.c
# The example's camera under qemu: synthetic frames.
FW_CAMERA_SRC := tests/firmware/synth_camera.c tests/firmware/fw_synth.c tools/common/scene.c
FW_CPPFLAGS := -Iinclude -Itools/common -Itools/firmware -Itests/firmware -I$(FW_DIR)
FW_CFLAGS := $(WARN) -Werror -O2 -g -ffp-contract=off

define CROSS_template
$(BUILD)/$(1)/obj/lib/%.o: lib/%.c
	@mkdir -p $$(@D)
	$$(CROSS_CC_$(1)) $$(CROSS_ARCH_$(1)) $$(LIB_CPPFLAGS) $$(CROSS_LIB_FLAGS) $$(CROSS_CFLAGS) \
	  $$(DEPFLAGS) -c $$< -o $$@

$(BUILD)/$(1)/librectcal.a: $(LIB_SRC:%.c=$(BUILD)/$(1)/obj/%.o)
	rm -f $$@
	$$(CROSS_BIN_$(1))ar rcs $$@ $$^
endef

# Firmware images for the qemu boards: our startup, linker script and
# semihosting (tools/firmware), newlib's libc/libm for mem* and math, no
# startup files and no _sbrk (a malloc anywhere fails to link).
define FW_template
$(BUILD)/$(1)/fw_test.elf: $(FW_TEST_SRC) tools/firmware/board_mps2.c $(BUILD)/$(1)/librectcal.a \
  $(FW_DIR)/fw_have.h $(wildcard tools/firmware/*.ld tools/firmware/*.h tests/firmware/*.h)
	$$(CROSS_CC_$(1)) $$(CROSS_ARCH_$(1)) $$(FW_CPPFLAGS) -DBOARD_NAME='"$(1)"' $$(FW_CFLAGS) \
	  -ffunction-sections -fdata-sections -nostartfiles -Wl,--gc-sections \
	  -Ltools/firmware -T $$(FW_BOARD_$(1)).ld -Wl,-Map,$$@.map -o $$@ \
	  $(FW_TEST_SRC) tools/firmware/board_mps2.c $(BUILD)/$(1)/librectcal.a -lm -lc -lgcc

$(BUILD)/$(1)/example.o: tools/firmware/example_main.c $(wildcard include/rectcal/*.h)
	@mkdir -p $$(@D)
	$$(CROSS_CC_$(1)) $$(CROSS_ARCH_$(1)) $$(FW_CPPFLAGS) $$(FW_CFLAGS) -ffunction-sections \
	  -fdata-sections -c $$< -o $$@

# Links once the detector and the solver are in librectcal (fw_have.h),
# with the synthetic camera for qemu.
$(BUILD)/$(1)/example.elf: $(BUILD)/$(1)/example.o tools/firmware/board_mps2.c $(FW_CAMERA_SRC) \
  $(BUILD)/$(1)/librectcal.a $(FW_DIR)/fw_have.h
	@if grep -q 'FW_HAVE_EXAMPLE 1' $(FW_DIR)/fw_have.h; then \
	  echo "$$(CROSS_CC_$(1)) ... -o $$@"; \
	  $$(CROSS_CC_$(1)) $$(CROSS_ARCH_$(1)) $$(FW_CPPFLAGS) -DBOARD_NAME='"$(1)"' $$(FW_CFLAGS) \
	    -nostartfiles -Wl,--gc-sections -Ltools/firmware -T $$(FW_BOARD_$(1)).ld -o $$@ \
	    $(BUILD)/$(1)/example.o tools/firmware/board_mps2.c $(FW_CAMERA_SRC) \
	    $(BUILD)/$(1)/librectcal.a -lm -lc -lgcc; \
	else echo "example: $$@ not linked yet: $$$$(grep FW_MISSING $(FW_DIR)/fw_have.h)"; fi
endef

$(foreach t,$(CROSS_TARGETS),$(eval $(call CROSS_template,$(t))))
$(foreach t,$(CROSS_ARM),$(eval $(call FW_template,$(t))))

# Which entry points librectcal has, so the firmware test grows with it.
$(FW_DIR)/fw_have.h: $(BUILD)/cortex-m7/librectcal.a tools/firmware/fw_have.sh
	@mkdir -p $(@D)
	sh tools/firmware/fw_have.sh $(CROSS_PREFIX_ARM)nm $< > $@.tmp && mv $@.tmp $@

# The same test natively, to compare the targets' results with.
$(FW_DIR)/fw_test_host: $(FW_TEST_SRC) tools/firmware/board_host.c $(STATIC_LIB) $(FW_DIR)/fw_have.h \
  $(wildcard tools/firmware/*.h tests/firmware/*.h)
	$(CC) $(FW_CPPFLAGS) $(CPPFLAGS) -D_POSIX_C_SOURCE=200809L $(FW_CFLAGS) $(SANFLAGS) $(LDFLAGS) \
	  -o $@ $(FW_TEST_SRC) tools/firmware/board_host.c $(STATIC_LIB) -lm

cross: $(foreach t,$(CROSS_TARGETS),$(BUILD)/$(t)/librectcal.a) \
  $(foreach t,$(CROSS_ARM),$(BUILD)/$(t)/fw_test.elf $(BUILD)/$(t)/example.elf)

# Imports, mutable globals, size budget, stack, then the firmware test
# under qemu on both boards compared with the host (tools/firmware/cross_check.sh).
cross-check: cross $(FW_DIR)/fw_test_host
	BUILD=$(BUILD) CROSS_PREFIX_ARM=$(CROSS_PREFIX_ARM) CROSS_PREFIX_RV64=$(CROSS_PREFIX_RV64) \
	  QEMU_ARM=$(QEMU_ARM) CROSS_TARGETS="$(CROSS_TARGETS)" sh tools/firmware/cross_check.sh

# After an intended growth: rewrite the budget from this build, then commit it.
size-budget: cross
	BUILD=$(BUILD) CROSS_PREFIX_ARM=$(CROSS_PREFIX_ARM) CROSS_PREFIX_RV64=$(CROSS_PREFIX_RV64) \
	  CROSS_TARGETS="$(CROSS_TARGETS)" sh tools/firmware/cross_check.sh --write-budget

# ---- install ---------------------------------------------------------------
install: all
	install -d $(DESTDIR)$(BINDIR) $(DESTDIR)$(LIBDIR)/pkgconfig $(DESTDIR)$(INCLUDEDIR)/rectcal
	install -m 0755 $(TOOL_BIN) $(DESTDIR)$(BINDIR)/rectcal
	install -m 0644 $(STATIC_LIB) $(DESTDIR)$(LIBDIR)/librectcal.a
	install -m 0755 $(SHARED_LIB) $(DESTDIR)$(LIBDIR)/librectcal.so.$(VERSION)
	ln -sf librectcal.so.$(VERSION) $(DESTDIR)$(LIBDIR)/librectcal.so.$(SOMAJOR)
	ln -sf librectcal.so.$(SOMAJOR) $(DESTDIR)$(LIBDIR)/librectcal.so
	install -m 0644 include/rectcal.h $(DESTDIR)$(INCLUDEDIR)/rectcal.h
	install -m 0644 include/rectcal/*.h $(DESTDIR)$(INCLUDEDIR)/rectcal/
	printf '%s\n' $(PC_LINES) > $(DESTDIR)$(LIBDIR)/pkgconfig/rectcal.pc
	chmod 0644 $(DESTDIR)$(LIBDIR)/pkgconfig/rectcal.pc
	install -d $(DESTDIR)$(MANDIR)/man1 $(DESTDIR)$(MANDIR)/man8
	install -m 0644 tools/rectcal.1 $(DESTDIR)$(MANDIR)/man1/rectcal.1
	install -m 0644 daemon/rectcald.8 $(DESTDIR)$(MANDIR)/man8/rectcald.8
ifneq ($(wildcard daemon/main.c),)
	install -d $(DESTDIR)$(SBINDIR) $(DESTDIR)$(SYSTEMDDIR) $(DESTDIR)$(SYSUSERSDIR) \
	  $(DESTDIR)$(SYSCONFDIR)
	install -m 0755 $(DAEMON_BIN) $(DESTDIR)$(SBINDIR)/rectcald
# the units name /usr/sbin and /etc, as a distribution installs them
	for u in rectcald.service rectcald-oneshot.service; do \
	  sed -e 's|/usr/sbin/rectcald|$(SBINDIR)/rectcald|' \
	      -e 's|/etc/rectcald.conf|$(SYSCONFDIR)/rectcald.conf|' \
	      daemon/systemd/$$u > $(DESTDIR)$(SYSTEMDDIR)/$$u && \
	  chmod 0644 $(DESTDIR)$(SYSTEMDDIR)/$$u || exit 1; done
	install -m 0644 daemon/systemd/rectcald.sysusers $(DESTDIR)$(SYSUSERSDIR)/rectcald.conf
# an edited config is never overwritten
	[ -e $(DESTDIR)$(SYSCONFDIR)/rectcald.conf ] || \
	  install -m 0644 daemon/systemd/rectcald.conf $(DESTDIR)$(SYSCONFDIR)/rectcald.conf
endif

uninstall:
	rm -f $(DESTDIR)$(BINDIR)/rectcal
# this version's library only: another soname may still serve older programs
	rm -f $(DESTDIR)$(LIBDIR)/librectcal.a $(DESTDIR)$(LIBDIR)/librectcal.so \
	  $(DESTDIR)$(LIBDIR)/librectcal.so.$(SOMAJOR) $(DESTDIR)$(LIBDIR)/librectcal.so.$(VERSION)
	rm -f $(DESTDIR)$(INCLUDEDIR)/rectcal.h
	rm -rf $(DESTDIR)$(INCLUDEDIR)/rectcal
	rm -f $(DESTDIR)$(LIBDIR)/pkgconfig/rectcal.pc
	rm -f $(DESTDIR)$(MANDIR)/man1/rectcal.1 $(DESTDIR)$(MANDIR)/man8/rectcald.8
	rm -f $(DESTDIR)$(SBINDIR)/rectcald $(DESTDIR)$(SYSUSERSDIR)/rectcald.conf
	rm -f $(DESTDIR)$(SYSTEMDDIR)/rectcald.service $(DESTDIR)$(SYSTEMDDIR)/rectcald-oneshot.service
# the config only when unedited
	! cmp -s daemon/systemd/rectcald.conf $(DESTDIR)$(SYSCONFDIR)/rectcald.conf || \
	  rm -f $(DESTDIR)$(SYSCONFDIR)/rectcald.conf

clean:
	rm -rf build

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)
