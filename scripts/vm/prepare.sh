#!/usr/bin/env bash
# Prepares the vcan test VM: Debian's kernel image and an initramfs with busybox, the
# virtio/9p/overlay/CAN modules and scripts/vm/init. Idempotent: it downloads and
# builds only what is missing or out of date, and prints the directory that holds
# vmlinuz and initrd.gz.
#
# The cache lives outside the source tree: $MQRBF_VM_CACHE, by default
# ${XDG_CACHE_HOME:-~/.cache}/mqrbf/vcan-vm. MQRBF_VM_KERNEL pins the kernel
# version (e.g. 6.1.0-58); by default it is the one linux-image-amd64 depends on.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
if [ -n "${MQRBF_VM_CACHE:-}" ]; then
  cache=$MQRBF_VM_CACHE
elif [ -n "${XDG_CACHE_HOME:-}" ] || [ -n "${HOME:-}" ]; then
  cache=${XDG_CACHE_HOME:-$HOME/.cache}/mqrbf/vcan-vm
else
  cache=${TMPDIR:-/tmp}/mqrbf-vcan-vm-$(id -u)
fi

# In load order: insmod does not resolve dependencies (there is no depmod here).
# sch_tbf lets a test shape a vcan like a real bus, to provoke transmit back-pressure.
modules=(virtio_ring virtio virtio_pci_modern_dev virtio_pci_legacy_dev virtio_pci
         9pnet 9pnet_virtio netfs fscache 9p overlay can can-raw can-dev vcan sch_tbf)

die() { echo "prepare-vm: $*" >&2; exit 1; }

for tool in apt-get apt-cache dpkg cpio gzip flock; do
  command -v "$tool" >/dev/null || die "$tool not found (scripts/setup.sh installs what is needed)"
done
busybox=$(command -v busybox) || die "busybox not found (the busybox-static package)"
if ldd "$busybox" >/dev/null 2>&1; then
  die "$busybox is dynamically linked; the initramfs has no libc (install busybox-static)"
fi

# Two test runs at once (two build trees) must not build the same files together.
mkdir -p "$cache"
exec 9>"$cache/.lock"
flock 9

# The version Debian's linux-image-amd64 points at, from the apt lists.
kernel_version_from_apt() {
  apt-cache depends linux-image-amd64 2>/dev/null |
    sed -n 's/^ *Depends: linux-image-\(.*\)-amd64$/\1/p' | head -n 1 || true
}

version=${MQRBF_VM_KERNEL:-}
if [ -z "$version" ]; then
  version=$(kernel_version_from_apt)
fi
if [ -z "$version" ]; then
  # No apt lists (apt-get update never ran): use a kernel fetched before, if any.
  version=$(find "$cache" -maxdepth 1 -name 'kernel-*' -printf '%f\n' | sed 's/^kernel-//' | sort -V | tail -n 1 || true)
fi
if [ -z "$version" ] && [ "$(id -u)" -eq 0 ]; then
  # A fresh machine whose packages were all present never ran apt-get update.
  apt-get update -q >&2 || true
  version=$(kernel_version_from_apt)
fi
[ -n "$version" ] || die "cannot tell the kernel version: apt-cache depends linux-image-amd64 names none (run apt-get update)"

kernel_dir=$cache/kernel-$version
vmlinuz=$kernel_dir/boot/vmlinuz-$version-amd64
if [ ! -f "$vmlinuz" ] || [ "$(cat "$kernel_dir/modules.list" 2>/dev/null)" != "$(printf '%s\n' "${modules[@]}")" ]; then
  echo "prepare-vm: fetching linux-image-$version-amd64" >&2
  download=$(mktemp -d "$cache/download.XXXXXX")
  trap 'rm -rf "$download"' EXIT
  (cd "$download" && apt-get download -q "linux-image-$version-amd64" >&2) ||
    die "apt-get download linux-image-$version-amd64 failed"
  dpkg -x "$download"/linux-image-*.deb "$download/root"
  # Keep only the kernel and the modules the VM loads (the package unpacks to 400 MB).
  mkdir -p "$download/keep/boot" "$download/keep/modules"
  mv "$download/root/boot/vmlinuz-$version-amd64" "$download/keep/boot/"
  for module in "${modules[@]}"; do
    found=$(find "$download/root/lib/modules/$version-amd64/kernel" -name "$module.ko" -print -quit)
    [ -n "$found" ] || die "module $module.ko not found in linux-image-$version-amd64"
    mv "$found" "$download/keep/modules/"
  done
  printf '%s\n' "${modules[@]}" > "$download/keep/modules.list"
  rm -rf "$kernel_dir"
  mv "$download/keep" "$kernel_dir"
fi

# The initramfs is rebuilt when any of its inputs changes.
out=$cache/vm-$version
inputs_hash=$( { cat "$here/init"; echo "${modules[*]}"; sha256sum "$busybox"; } | sha256sum | cut -c1-16)
if [ ! -f "$out/initrd.gz" ] || [ "$(cat "$out/inputs" 2>/dev/null)" != "$inputs_hash" ]; then
  echo "prepare-vm: building the initramfs for $version" >&2
  staging=$(mktemp -d "$cache/initramfs.XXXXXX")
  mkdir -p "$staging"/{bin,modules,proc,sys,dev}
  cp "$busybox" "$staging/bin/busybox"
  for module in "${modules[@]}"; do
    cp "$kernel_dir/modules/$module.ko" "$staging/modules/"
  done
  printf '%s\n' "${modules[@]}" > "$staging/modules.order"
  install -m 0755 "$here/init" "$staging/init"
  mkdir -p "$out"
  (cd "$staging" && find . -print0 | cpio --null -o -H newc --quiet) | gzip -1 > "$out/initrd.gz.tmp"
  mv "$out/initrd.gz.tmp" "$out/initrd.gz"
  cp "$vmlinuz" "$out/vmlinuz"
  echo "$inputs_hash" > "$out/inputs"
  rm -rf "$staging"
fi

echo "$out"
