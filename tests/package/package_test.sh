#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The Debian package as a lab's IT person installs it: built with CPack
# from the Release build, checked by lintian (no errors), installed with
# apt-get into a clean Debian root (debootstrap, minbase, cached as a
# tarball), and run from the installed paths as the service's user: the
# plugins, validate and a 2-second demo; the service unit checked by
# systemd-analyze verify in that root.
#
#   package_test.sh BUILD_DIR WORK_DIR
#
# Exit 77 (skipped, with the reason) only where a clean root cannot be made
# (not root, or the Debian mirror cannot be reached).
set -euo pipefail
build=$(cd "$1" && pwd)
work=$2
mkdir -p "$work"
work=$(cd "$work" && pwd)
root="$work/root"
cache="$work/clean-root.tar"
fail() { echo "FAIL: $*" >&2; exit 1; }
skip() { echo "SKIP: $*" >&2; exit 77; }

# 1. The package.
rm -f "$work"/*.deb
(cd "$build" && cpack -G DEB -B "$work" > "$work/cpack.log" 2>&1) || { cat "$work/cpack.log" >&2; fail "cpack"; }
deb=$(ls "$work"/strainflow_*.deb)
echo "package: $(basename "$deb"), $(du -k "$deb" | cut -f1) KiB"
dpkg-deb -f "$deb" Depends | grep -q "libddsc0" || fail "Depends lacks the DDS runtime: $(dpkg-deb -f "$deb" Depends)"
dpkg-deb -c "$deb" > "$work/contents.txt"
for want in usr/bin/strainflow usr/lib/x86_64-linux-gnu/strainflow/plugins/sf_sim.so usr/include/strainflow/abi.h \
            usr/lib/x86_64-linux-gnu/cmake/strainflow/strainflowConfig.cmake usr/bin/strainflow-conformance \
            usr/share/strainflow/pipeline_configs/demo.yaml usr/share/doc/strainflow/copyright \
            usr/lib/systemd/system/strainflow@.service; do
  grep -q " \./$want\$" "$work/contents.txt" || fail "the package has no /$want"
done

# 2. lintian: warnings are listed, errors fail.
lintian --tag-display-limit 0 "$deb" > "$work/lintian.log" 2>&1 || true
grep -v "root privileges" "$work/lintian.log" || true
if grep -q "^E:" "$work/lintian.log"; then fail "lintian reports errors"; fi
echo "lintian: no errors ($(grep -c '^W:' "$work/lintian.log" || true) warnings)"

# 3. A clean root.
[ "$(id -u)" -eq 0 ] || skip "a clean root needs root (debootstrap, chroot)"
cleanup() {
  for m in "$root/proc" "$root/dev/pts" "$root/dev"; do mountpoint -q "$m" 2> /dev/null && umount -l "$m"; done
  true
}
trap cleanup EXIT
mirror=$(bash "$(dirname "$0")/debian_mirror.sh") || fail "debian_mirror.sh: no mirror for the clean root"
if [ ! -s "$cache" ]; then
  rm -rf "$root.new"
  echo "clean root: debootstrap --variant=minbase bookworm from $mirror"
  if ! debootstrap --variant=minbase bookworm "$root.new" "$mirror" > "$work/debootstrap.log" 2>&1; then
    tail -5 "$work/debootstrap.log" >&2
    skip "debootstrap could not make a clean root from $mirror"
  fi
  tar -C "$root.new" -cf "$cache" .
  rm -rf "$root.new"
fi
cleanup
rm -rf "$root"
mkdir -p "$root"
tar -C "$root" -xf "$cache"
cp /etc/resolv.conf "$root/etc/resolv.conf"
mount -t proc proc "$root/proc"
mount --bind /dev "$root/dev"
cp "$deb" "$root/tmp/"
in_root() { chroot "$root" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root "$@"; }
in_root apt-get update -q > "$work/apt.log" 2>&1 || { tail -5 "$work/apt.log" >&2; skip "apt-get update in the clean root failed"; }
# What the package says it needs, from the mirror; systemd for the unit's check.
DEBIAN_FRONTEND=noninteractive in_root apt-get install -y -q --no-install-recommends "/tmp/$(basename "$deb")" systemd \
  >> "$work/apt.log" 2>&1 || { tail -20 "$work/apt.log" >&2; fail "apt-get install ./$(basename "$deb") in a clean root"; }
echo "apt-get install ./$(basename "$deb"): ok in a clean bookworm root"

# 4. From the installed paths, as the service's user.
in_root getent passwd strainflow > /dev/null || fail "postinst made no strainflow user"
as_user() { in_root setpriv --reuid=strainflow --regid=strainflow --clear-groups "$@"; }
as_user /usr/bin/strainflow plugins > "$work/plugins.txt" 2>&1 || { cat "$work/plugins.txt" >&2; fail "strainflow plugins"; }
for p in sim condition lagrange chain global csv record mcap dds ros2 view; do
  grep -q "^$p " "$work/plugins.txt" || fail "strainflow plugins does not list $p: $(cat "$work/plugins.txt")"
done
as_user /usr/bin/strainflow validate /usr/share/strainflow/pipeline_configs/demo.yaml || fail "validate demo.yaml"
as_user /usr/bin/strainflow run /usr/share/strainflow/pipeline_configs/demo.yaml --duration 2 --quiet \
  --set nodes.csv.path=/tmp/demo.csv || fail "the 2-second demo"
rows=$(($(wc -l < "$root/tmp/demo.csv") - 1))
[ "$rows" -ge 1500 ] || fail "the 2-second demo at 1 kHz wrote $rows scans"
echo "installed: plugins listed, demo.yaml validated, a 2 s demo wrote $rows scans"

# 5. A rig as docs/deployment.md sets it up, run with the
# unit's own command line as its user (no systemd runs in the root), its
# cutoff changed and reloaded by SIGHUP: one recording, every scan once.
in_root mkdir -p /etc/strainflow/robots
in_root cp /usr/share/strainflow/robots/unlv_three_link_urdf.yaml /usr/share/strainflow/robots/unlv_three_link.urdf /etc/strainflow/robots/
in_root cp /usr/share/strainflow/rig.yaml /etc/strainflow/rig1.yaml
as_user /usr/bin/strainflow validate /etc/strainflow/rig1.yaml > /dev/null || fail "validate /etc/strainflow/rig1.yaml"
cmd=$(sed -n 's/^ExecStart=//p' "$root/usr/lib/systemd/system/strainflow@.service" | sed 's/%i/rig1/g; s/--summary-every 60/--summary-every 0.5/')
(cd "$root" && chroot "$root" /usr/bin/env -i PATH=/usr/bin:/bin setpriv --reuid=strainflow --regid=strainflow --clear-groups \
  sh -c "cd /var/lib/strainflow && exec $cmd" > "$work/service.out" 2> "$work/service.err") &
svc=$!
sleep 2
sed -i 's/lowpass_hz: 200/lowpass_hz: 100/' "$root/etc/strainflow/rig1.yaml"
pkill -HUP -f "strainflow run /etc/strainflow/rig1.yaml" || fail "no service process to reload"
sleep 2
pkill -TERM -f "strainflow run /etc/strainflow/rig1.yaml" || true
rc=0
wait $svc || rc=$?
cat "$work/service.err"
[ "$rc" -eq 143 ] || fail "the service's command exited $rc after SIGTERM (143 expected)"
grep -q "reload 1: /etc/strainflow/rig1.yaml accepted; kept running: acquire, rec" "$work/service.err" || fail "no reload in the log"
in_root /usr/bin/strainflow convert /var/lib/strainflow/rig.sfrec /tmp/rig.csv > /dev/null 2>&1 || fail "the rig's recording does not convert"
awk -F, 'NR > 1 { if ($1 != NR - 2) { print "gap at line " NR ": seq " $1; bad = 1; exit } } END { exit bad }' \
  "$root/tmp/rig.csv" || fail "the recording across the reload is not every scan once"
echo "rig1: ran as strainflow, reloaded on SIGHUP, $(($(wc -l < "$root/tmp/rig.csv") - 1)) scans recorded, none missing"

# 6. The service unit.
in_root systemd-analyze verify strainflow@rig1.service > "$work/verify.log" 2>&1 || { cat "$work/verify.log" >&2; fail "systemd-analyze verify strainflow@rig1.service"; }
[ ! -s "$work/verify.log" ] || { cat "$work/verify.log" >&2; fail "systemd-analyze verify has complaints"; }
echo "systemd-analyze verify strainflow@rig1.service: clean"
