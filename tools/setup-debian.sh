#!/usr/bin/env bash
# Installs what cobble needs on Debian 12 that a fresh machine lacks:
# the Vulkan loader (and its C headers, for the C API's example host),
# lavapipe (Mesa's CPU Vulkan driver), the validation layers and tools,
# Debian's shaderc with the glslang and SPIRV-Tools static libraries it
# links with (so the shader compiler is not built from source; see
# .cargo/config.toml), g++ for nv-flip's C++, and for the viewer the X11
# client libraries winit loads at run time plus Xvfb
# (its tests open real windows on a private X server), and `time`.
# Idempotent: installs only missing packages. Needs root or sudo.
set -euo pipefail
packages=(libvulkan1 libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers vulkan-tools spirv-tools
          libshaderc-dev glslang-dev g++ python3 pkg-config time
          xvfb xauth libx11-6 libx11-xcb1 libxcursor1 libxi6 libxcb1 libxkbcommon0 libxkbcommon-x11-0)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
command -v cargo >/dev/null || { echo "setup: cargo not found; install Rust (https://rustup.rs)" >&2; exit 1; }
