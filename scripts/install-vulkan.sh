#!/usr/bin/env bash
# Installs a Vulkan software driver SAPIEN can render with (lavapipe from Mesa >= 24) into a
# project-owned folder, without changing the system's apt sources.
#
#   scripts/install-vulkan.sh DEST        (DEST defaults to .vendor/vulkan)
#
# Debian 13 ships Mesa 25 in its main archive; Debian 12 ships 22.3.6, which SAPIEN rejects
# (no descriptorBindingPartiallyBound), so there the driver comes from bookworm-backports.
# The package is only downloaded and unpacked; the ICD JSON written to DEST/icd.json is what
# VK_ICD_FILENAMES must point at. The Vulkan loader (libvulkan1) and the driver's shared-library
# dependencies come from the system's own archive.
set -euo pipefail

dest=${1:-.vendor/vulkan}
mkdir -p "$dest"
dest=$(cd "$dest" && pwd)
stamp="$dest/icd.json"
if [ -s "$stamp" ] && [ -f "$(python3 -c 'import json,sys;print(json.load(open(sys.argv[1]))["ICD"]["library_path"])' "$stamp")" ]; then
    echo "vulkan: lavapipe already installed in $dest"
    exit 0
fi

if ! command -v apt-get >/dev/null; then
    echo "vulkan: apt-get not found; install a Vulkan driver with Mesa >= 24 lavapipe yourself" >&2
    echo "        and point VK_ICD_FILENAMES at its ICD JSON (see docs/install.md)" >&2
    exit 1
fi

sudo=""
[ "$(id -u)" = 0 ] || sudo="sudo"

. /etc/os-release
arch=$(dpkg --print-architecture)
triplet=$(dpkg-architecture -qDEB_HOST_MULTIARCH 2>/dev/null || echo "$(uname -m)-linux-gnu")

# The loader and the driver's runtime dependencies (LLVM, libdrm, xcb…) from the system archive.
need=()
dpkg -s libvulkan1 >/dev/null 2>&1 || need+=(libvulkan1)
dpkg -s mesa-vulkan-drivers >/dev/null 2>&1 || need+=(mesa-vulkan-drivers)
if [ ${#need[@]} -gt 0 ]; then
    echo "vulkan: apt-get install ${need[*]}"
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${need[@]}"
fi

work="$dest/apt"
mkdir -p "$work/lists/partial" "$work/cache/archives/partial" "$work/deb"
mirror=$(grep -hoE '^URIs: *[^ ]+' /etc/apt/sources.list.d/*.sources 2>/dev/null | head -n1 | awk '{print $2}')
[ -n "$mirror" ] || mirror=$(grep -hoE '^deb +[^ ]+' /etc/apt/sources.list 2>/dev/null | head -n1 | awk '{print $2}')
[ -n "$mirror" ] || mirror="http://deb.debian.org/debian"

case "${VERSION_CODENAME:-}" in
    bookworm) suite="bookworm-backports"; pkg="mesa-vulkan-drivers/bookworm-backports" ;;
    *) suite="${VERSION_CODENAME:-stable}"; pkg="mesa-vulkan-drivers" ;;
esac
echo "deb $mirror $suite main" > "$work/sources.list"
aptopts=(-o "Dir::Etc::sourcelist=$work/sources.list" -o "Dir::Etc::sourceparts=-"
         -o "Dir::State::Lists=$work/lists" -o "Dir::Cache=$work/cache"
         -o "APT::Get::List-Cleanup=0" -o "Debug::NoLocking=1" -o "APT::Sandbox::User=root")
echo "vulkan: downloading $pkg from $mirror"
apt-get "${aptopts[@]}" update -qq
(cd "$work/deb" && rm -f ./*.deb && apt-get "${aptopts[@]}" download "$pkg")
deb=$(ls "$work/deb"/mesa-vulkan-drivers_*.deb | head -n1)
rm -rf "$dest/root"
dpkg-deb -x "$deb" "$dest/root"
lib="$dest/root/usr/lib/$triplet/libvulkan_lvp.so"
[ -f "$lib" ] || { echo "vulkan: $lib missing from $deb" >&2; exit 1; }
version=$(dpkg-deb -f "$deb" Version)
api=$(python3 -c 'import json,glob,sys;print(json.load(open(glob.glob(sys.argv[1])[0]))["ICD"]["api_version"])' \
      "$dest/root/usr/share/vulkan/icd.d/lvp_icd*.json" 2>/dev/null || echo "1.3.0")
tmp="$stamp.tmp.$$"
printf '{"file_format_version": "1.0.0", "ICD": {"library_path": "%s", "api_version": "%s"}}\n' "$lib" "$api" > "$tmp"
mv "$tmp" "$stamp"
rm -rf "$work/cache"
echo "vulkan: lavapipe $version installed; VK_ICD_FILENAMES=$stamp"
