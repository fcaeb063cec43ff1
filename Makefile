# rectcal: one plain Makefile.
#
#   make                 build/rectcal, build/rectcald, build/librectcal.{a,so}, build/rectcal.pc
#   make check           the test suite (CMocka units, CLI and end-to-end scripts)
#   make check-slow      the long Monte Carlo runs
#   make bench           benchmarks (median times, workspace sizes)
#   make demo            calibrate from a bundled recorded set, no camera needed
#   make cross           firmware builds of lib/ under build/<target>/
#   make install         under $(DESTDIR)$(PREFIX) (SBINDIR, SYSTEMDDIR, SYSCONFDIR... too)
#   make SANITIZE=1 ...  everything with ASan and UBSan, under build/san/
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

VERSION := 0.1.0
SOMAJOR := 0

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

# ---- sources --------------------------------------------------------------
LIB_SRC := $(sort $(wildcard lib/*.c))
COMMON_SRC := $(sort $(wildcard tools/common/*.c))
TOOL_SRC := $(sort $(wildcard tools/*.c))
DAEMON_SRC := $(sort $(wildcard daemon/*.c))
TEST_SRC := $(sort $(wildcard tests/unit/test_*.c))
CVTEST_SRC := $(sort $(wildcard tests/cv/test_*.cpp))
SLOW_SRC := $(sort $(wildcard tests/slow/slow_*.c))
BENCH_SRC := $(sort $(wildcard tools/bench/bench_*.c))

LIB_OBJ := $(LIB_SRC:%.c=$(BUILD)/obj/%.o)
COMMON_OBJ := $(COMMON_SRC:%.c=$(BUILD)/obj/%.o)
TOOL_OBJ := $(TOOL_SRC:%.c=$(BUILD)/obj/%.o)
DAEMON_OBJ := $(DAEMON_SRC:%.c=$(BUILD)/obj/%.o)
# Everything of the daemon but main() also goes into an archive the unit
# tests link, so they can test its modules (config, session, capture...).
DAEMON_LIB_OBJ := $(filter-out $(BUILD)/obj/daemon/main.o,$(DAEMON_OBJ))
TEST_BIN := $(TEST_SRC:tests/unit/%.c=$(BUILD)/tests/%)
CVTEST_BIN := $(CVTEST_SRC:tests/cv/%.cpp=$(BUILD)/tests/%)
SLOW_BIN := $(SLOW_SRC:tests/slow/%.c=$(BUILD)/slow/%)
BENCH_BIN := $(BENCH_SRC:tools/bench/%.c=$(BUILD)/%)

STATIC_LIB := $(BUILD)/librectcal.a
SHARED_LIB := $(BUILD)/librectcal.so
COMMON_LIB := $(BUILD)/librectcal-common.a
DAEMON_LIB := $(BUILD)/librectcald.a
TOOL_BIN := $(BUILD)/rectcal
DAEMON_BIN := $(BUILD)/rectcald
PC_FILE := $(BUILD)/rectcal.pc

HOST_LIBS := $(COMMON_LIB) $(STATIC_LIB) $(PNG_LIBS) $(JPEG_LIBS) -lm
TEST_LIBS := $(DAEMON_LIB) $(HOST_LIBS) $(CMOCKA_LIBS) $(GSL_LIBS) $(YAML_LIBS)

ALL := $(STATIC_LIB) $(SHARED_LIB) $(PC_FILE)
ifneq ($(TOOL_SRC),)
ALL += $(TOOL_BIN)
endif
ifneq ($(wildcard daemon/main.c),)
ALL += $(DAEMON_BIN)
endif

.PHONY: all check check-slow bench demo cross install uninstall clean tests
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

# ---- the library -----------------------------------------------------------
$(STATIC_LIB): $(LIB_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	$(AR) rcs $@ $^

$(SHARED_LIB): $(LIB_OBJ)
	@mkdir -p $(@D)
	$(CC) -shared -Wl,-soname,librectcal.so.$(SOMAJOR) $(SANFLAGS) $(LDFLAGS) -o $@ $^ -lm

$(PC_FILE): Makefile
	@mkdir -p $(@D)
	printf '%s\n' 'prefix=$(PREFIX)' 'libdir=$(LIBDIR)' 'includedir=$(INCLUDEDIR)' '' \
	  'Name: rectcal' 'Description: camera self-calibration from views of a rectangle' \
	  'Version: $(VERSION)' 'Libs: -L$${libdir} -lrectcal' 'Libs.private: -lm' \
	  'Cflags: -I$${includedir}' > $@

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
	$(CC) $(SANFLAGS) $(LDFLAGS) -o $@ $(DAEMON_OBJ) $(HOST_LIBS)

# ---- tests -----------------------------------------------------------------
$(BUILD)/tests/%: tests/unit/%.c $(DAEMON_LIB) $(COMMON_LIB) $(STATIC_LIB)
	@mkdir -p $(@D)
	$(CC) $(HOST_CPPFLAGS) -Itests -Idaemon $(CPPFLAGS) $(HOST_CFLAGS) $(CFLAGS) $(DEPFLAGS) $(LDFLAGS) \
	  -o $@ $< $(TEST_LIBS)

$(BUILD)/tests/%: $(BUILD)/obj/tests/cv/%.o $(COMMON_LIB) $(STATIC_LIB)
	@mkdir -p $(@D)
	$(CXX) $(SANFLAGS) $(LDFLAGS) -o $@ $< $(HOST_LIBS) $(OPENCV_LIBS) $(YAML_LIBS)

$(BUILD)/slow/%: tests/slow/%.c $(DAEMON_LIB) $(COMMON_LIB) $(STATIC_LIB)
	@mkdir -p $(@D)
	$(CC) $(HOST_CPPFLAGS) -Itests -Idaemon $(CPPFLAGS) $(HOST_CFLAGS) $(CFLAGS) $(DEPFLAGS) $(LDFLAGS) \
	  -o $@ $< $(TEST_LIBS)

tests: all $(TEST_BIN) $(CVTEST_BIN)

# The dependency check runs first: it installs missing Debian packages as
# root, or names them and stops.
check:
	@sh tools/deps.sh test
	@$(MAKE) --no-print-directory tests
	BUILD=$(BUILD) sh tests/run.sh $(BUILD)/tests tests/cli

check-slow:
	@sh tools/deps.sh test
	@$(MAKE) --no-print-directory all $(SLOW_BIN)
	BUILD=$(BUILD) sh tests/run.sh $(BUILD)/slow

# ---- benchmarks and demo ---------------------------------------------------
$(BUILD)/bench_%: tools/bench/bench_%.c $(COMMON_LIB) $(STATIC_LIB)
	@mkdir -p $(@D)
	$(CC) $(HOST_CPPFLAGS) $(CPPFLAGS) $(HOST_CFLAGS) $(CFLAGS) $(DEPFLAGS) $(LDFLAGS) \
	  -o $@ $< $(HOST_LIBS)

bench: all $(BENCH_BIN)
	@for b in $(BENCH_BIN); do echo "== $$b"; $$b || exit 1; done

demo:
	@sh tools/deps.sh build
	@$(MAKE) --no-print-directory all
	sh tools/demo.sh $(BUILD)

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
	install -m 0644 $(PC_FILE) $(DESTDIR)$(LIBDIR)/pkgconfig/rectcal.pc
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
	rm -f $(DESTDIR)$(LIBDIR)/librectcal.a $(DESTDIR)$(LIBDIR)/librectcal.so*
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
