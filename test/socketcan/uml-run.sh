#!/usr/bin/env bash
# Runs a command inside one user-mode-linux VM whose kernel has the CAN stack,
# for hosts whose own kernel has no CAN (see ../shared/notes/socketcan-in-uml.md).
#
#   test/socketcan/uml-run.sh [--timeout S] [--mem M] <command> [args...]
#
# The VM's root file system is the host's / (hostfs), so host-built binaries run
# unchanged, in the current directory, with the current environment. Inside:
# proc/sysfs/devpts mounted, tmpfs on /dev/shm and /run, the can, can-raw,
# can-bcm, vcan and sch_tbf modules loaded (others load on demand), vcan0 and
# vcan1 up. The command runs as root with stdin from /dev/null; its output
# comes back without \r; its exit status is this script's exit status (124 if
# the VM timed out, 125 if the VM failed to start or report a status).
# Packages: user-mode-linux kmod iproute2 (tools/setup-debian.sh).
set -euo pipefail

timeout_s=600
mem=384M
while [ $# -gt 0 ]; do
  case "$1" in
    --timeout) timeout_s=$2; shift 2 ;;
    --mem) mem=$2; shift 2 ;;
    --) shift; break ;;
    *) break ;;
  esac
done
[ $# -gt 0 ] || { echo "usage: $0 [--timeout S] [--mem M] <command> [args...]" >&2; exit 2; }

uml=$(command -v linux.uml || true)
[ -n "$uml" ] || { echo "uml-run: linux.uml not found (apt-get install user-mode-linux)" >&2; exit 125; }
moddir=$(ls -d /usr/lib/uml/modules/*/ 2>/dev/null | head -n1)
[ -n "$moddir" ] || { echo "uml-run: no UML kernel modules under /usr/lib/uml/modules" >&2; exit 125; }
modprobe_bin=$(command -v modprobe || echo /sbin/modprobe)
[ -x "$modprobe_bin" ] || { echo "uml-run: modprobe not found (apt-get install kmod)" >&2; exit 125; }
ip_bin=$(command -v ip || echo /usr/sbin/ip)

ram=""
work=$(mktemp -d "${TMPDIR:-/tmp}/velest-uml.XXXXXX")
cleanup() { rm -rf "$work"; [ "$ram" = "$work/ram" ] || rm -rf "$ram"; }
trap cleanup EXIT

mkdir -p "$work/modroot/lib" "$work/uml"
# guest RAM is a file: on tmpfs when the host allows exec mappings there (faster), else next to the rest
ram=$(mktemp -d /dev/shm/velest-uml-ram.XXXXXX 2>/dev/null || true)
if [ -z "$ram" ] || findmnt -n -o OPTIONS -T /dev/shm 2>/dev/null | grep -q noexec; then
  [ -n "$ram" ] && rmdir "$ram"
  ram="$work/ram"
  mkdir -p "$ram"
fi
ln -s /usr/lib/uml/modules "$work/modroot/lib/modules"

# The command and the environment, quoted for the guest's shell.
{
  export -p | grep -v -E '^declare -x (BASH_|SHLVL|OLDPWD|_=)' || true
  printf 'cd %q\n' "$PWD"
  printf 'velest_cmd=('
  printf '%q ' "$@"
  printf ')\n'
} >"$work/env.sh"

cat >"$work/modprobe" <<EOF
#!/bin/sh
exec $modprobe_bin -d $work/modroot "\$@"
EOF
chmod +x "$work/modprobe"

cat >"$work/init" <<EOF
#!/bin/bash
# PID 1 of the VM.
export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mkdir -p /dev/pts && mount -t devpts devpts /dev/pts 2>/dev/null
mkdir -p /dev/shm && mount -t tmpfs tmpfs /dev/shm
mount -t tmpfs tmpfs /run
echo $work/modprobe > /proc/sys/kernel/modprobe
for m in can can-raw can-bcm vcan sch_tbf; do
  $work/modprobe \$m || echo "uml-run: could not load module \$m" >&2
done
$ip_bin link set lo up
for i in vcan0 vcan1; do
  $ip_bin link add dev \$i type vcan && $ip_bin link set \$i up
done
stty -onlcr 2>/dev/null
source $work/env.sh
"\${velest_cmd[@]}" </dev/null 2>&1 | cat
echo "\${PIPESTATUS[0]}" > $work/status
sync
echo o > /proc/sysrq-trigger
sleep 10
EOF
chmod +x "$work/init"

set +e
TMPDIR="$ram" timeout --kill-after=10 "$timeout_s" "$uml" mem="$mem" rootfstype=hostfs rootflags=/ rw \
  init="$work/init" con=null con0=null,fd:1 ssl=null uml_dir="$work/uml" quiet loglevel=1 pty.legacy_count=0 \
  </dev/null 2>&1 | tr -d '\r' | grep -v -E '^(Warning: tempdir .* is not on tmpfs|mmapper_init - find_iomem failed|Failed to initialize ubd device 0 .*|sysrq: Power Off|reboot: Power down)$'
vm_rc=${PIPESTATUS[0]}
set -e

if [ -s "$work/status" ]; then
  exit "$(cat "$work/status")"
fi
if [ "$vm_rc" -eq 124 ] || [ "$vm_rc" -eq 137 ]; then
  echo "uml-run: the VM did not finish within ${timeout_s} s" >&2
  exit 124
fi
echo "uml-run: the VM exited ($vm_rc) without reporting a status" >&2
exit 125
