#!/bin/sh
# make install and make uninstall: rectcal and rectcald, the static and
# shared library (with its soname links), the headers, rectcal.pc, the
# units (Type=notify and Type=oneshot, as the unprivileged user rectcald in
# group video; SBINDIR and SYSCONFDIR substituted) that systemd-analyze
# verify accepts, the sysusers file, the man pages (groff clean), the
# sample config (never over an edited one), and uninstall removing them
# (an edited config kept, another version's shared library too).
set -eu
. tests/cli/lib/daemon.sh
R="$T/root"
# a make under make check: no jobserver to inherit
mk() { env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make --no-print-directory "$@" BUILD="$BUILD"; }

mk install PREFIX="$R/usr" SYSCONFDIR="$R/etc" >"$T/install.log" 2>&1 || { last=install; fail "make install failed"; }
for f in usr/sbin/rectcald usr/bin/rectcal usr/lib/systemd/system/rectcald.service \
         usr/lib/systemd/system/rectcald-oneshot.service usr/lib/sysusers.d/rectcald.conf \
         usr/share/man/man8/rectcald.8 usr/share/man/man1/rectcal.1 etc/rectcald.conf \
         usr/lib/pkgconfig/rectcal.pc usr/include/rectcal.h; do
    [ -e "$R/$f" ] || fail "make install did not put $f"
done
[ -x "$R/usr/sbin/rectcald" ] || fail "rectcald is not executable"
# the library: static, shared with its soname links, every public header
for f in usr/lib/librectcal.a usr/lib/librectcal.so.0.2.0 usr/lib/librectcal.so.1 usr/lib/librectcal.so; do
    [ -e "$R/$f" ] || fail "make install did not put $f"
done
[ "$(readlink "$R/usr/lib/librectcal.so.1")" = librectcal.so.0.2.0 ] || fail "librectcal.so.1 is not a link to the library"
for h in include/rectcal/*.h; do
    cmp -s "$h" "$R/usr/$h" || fail "make install did not put $h"
done
# the units: a notify service and a oneshot, both as the unprivileged user
# rectcald in group video (which sysusers makes)
U="$R/usr/lib/systemd/system"
grep -qx 'Type=notify' "$U/rectcald.service" || fail "rectcald.service is not Type=notify"
grep -qx 'Type=oneshot' "$U/rectcald-oneshot.service" || fail "rectcald-oneshot.service is not Type=oneshot"
for u in rectcald.service rectcald-oneshot.service; do
    grep -qx 'User=rectcald' "$U/$u" || fail "$u does not run as User=rectcald"
    grep -qx 'SupplementaryGroups=video' "$U/$u" || fail "$u does not put rectcald in group video"
    grep -q '^User=root\|^CapabilityBoundingSet=.\|^AmbientCapabilities=.' "$U/$u" &&
        fail "$u grants privileges"
done
grep -qx 'u rectcald - .*' "$R/usr/lib/sysusers.d/rectcald.conf" &&
    grep -qx 'm rectcald video' "$R/usr/lib/sysusers.d/rectcald.conf" ||
    fail "rectcald.sysusers does not make the user rectcald a member of video"
grep -qx "prefix=$R/usr" "$R/usr/lib/pkgconfig/rectcal.pc" || fail "rectcal.pc names another prefix"
[ "$(PKG_CONFIG_PATH="$R/usr/lib/pkgconfig" pkg-config --cflags rectcal | sed "s/ *$//")" = "-I$R/usr/include" ] ||
    fail "pkg-config --cflags rectcal: $(PKG_CONFIG_PATH="$R/usr/lib/pkgconfig" pkg-config --cflags rectcal)"
grep -q "^ExecStart=$R/usr/sbin/rectcald --config $R/etc/rectcald.conf$" \
    "$R/usr/lib/systemd/system/rectcald.service" || fail "rectcald.service: paths not substituted"
grep -q "^ExecStart=$R/usr/sbin/rectcald --oneshot --config $R/etc/rectcald.conf" \
    "$R/usr/lib/systemd/system/rectcald-oneshot.service" || fail "rectcald-oneshot.service: paths"
# the sample as installed checks (exit 0) on a fresh install: the output's
# directory is the unit's StateDirectory, which systemd makes only when the
# unit starts, so where it is missing --check-config warns, and says why
"$R/usr/sbin/rectcald" --config "$R/etc/rectcald.conf" --check-config >"$T/check.log" 2>&1 ||
    { last=check; fail "the installed sample config does not check"; }
if [ ! -d /var/lib/rectcald ]; then
    expect_log check "^rectcald: warning: default output: output: the calibration files cannot be created in /var/lib/rectcald: No such file or directory; rectcald will refuse to start \(exit 2\) unless the directory exists and takes new files by then \(the units' StateDirectory= makes /var/lib/rectcald when they start\)"
fi
expect_log check "^rectcald: the settings are good"
for m in "$R/usr/share/man/man8/rectcald.8" "$R/usr/share/man/man1/rectcal.1"; do
    w=$(groff -man -ww -z "$m" 2>&1) || fail "groff failed on $m"
    [ -z "$w" ] || fail "groff warns on $m: $w"
done
# a refusal no restart can cure (2 configuration, 7 no capture device) is not
# restarted every RestartSec forever
grep -qx 'RestartPreventExitStatus=2 7' "$R/usr/lib/systemd/system/rectcald.service" ||
    fail "rectcald.service restarts after exit 2 and 7"
if command -v systemd-analyze >/dev/null; then
    MANPATH="$R/usr/share/man" systemd-analyze verify \
        "$R/usr/lib/systemd/system/rectcald.service" \
        "$R/usr/lib/systemd/system/rectcald-oneshot.service" >"$T/verify.log" 2>&1 ||
        { last=verify; fail "systemd-analyze verify refused the units"; }
    [ ! -s "$T/verify.log" ] || { last=verify; fail "systemd-analyze verify warns"; }
else
    echo "daemon_install: note: no systemd-analyze here; the units were not verified"
fi

# an edited config survives reinstall and uninstall
echo "views = 4" >> "$R/etc/rectcald.conf"
cp "$R/etc/rectcald.conf" "$T/edited.conf"
mk install PREFIX="$R/usr" SYSCONFDIR="$R/etc" >/dev/null 2>&1 || fail "second make install failed"
cmp -s "$R/etc/rectcald.conf" "$T/edited.conf" || fail "make install overwrote an edited config"
# another version's library (soname 0, still needed by programs built
# against 0.1.0) is not this uninstall's to remove
printf 'old\n' > "$R/usr/lib/librectcal.so.0.1.0"
ln -s librectcal.so.0.1.0 "$R/usr/lib/librectcal.so.0"
mk uninstall PREFIX="$R/usr" SYSCONFDIR="$R/etc" >"$T/uninstall.log" 2>&1 || { last=uninstall; fail "make uninstall failed"; }
[ -f "$R/usr/lib/librectcal.so.0.1.0" ] && [ -L "$R/usr/lib/librectcal.so.0" ] ||
    fail "make uninstall removed another version's library (librectcal.so.0, .so.0.1.0)"
rm -f "$R/usr/lib/librectcal.so.0.1.0" "$R/usr/lib/librectcal.so.0"
left=$(find "$R" -type f -o -type l | grep -v "^$R/etc/rectcald.conf$" || true)
[ -z "$left" ] || fail "make uninstall left: $left"
[ -f "$R/etc/rectcald.conf" ] || fail "make uninstall removed an edited config"

# DESTDIR: the units name the final paths, not the staging directory
mk install DESTDIR="$T/stage" PREFIX=/usr SYSCONFDIR=/etc >/dev/null 2>&1 || fail "DESTDIR install failed"
grep -q '^ExecStart=/usr/sbin/rectcald --config /etc/rectcald.conf$' \
    "$T/stage/usr/lib/systemd/system/rectcald.service" || fail "DESTDIR leaked into the unit"
mk uninstall DESTDIR="$T/stage" PREFIX=/usr SYSCONFDIR=/etc >/dev/null 2>&1 || fail "DESTDIR uninstall failed"
left=$(find "$T/stage" -type f -o -type l)
[ -z "$left" ] || fail "DESTDIR uninstall left: $left"
echo "daemon_install: passed"
