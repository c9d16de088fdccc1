#!/bin/sh
# Make sure the Vulkan loader finds NVIDIA's ICD: the container runtime mounts the driver
# library (libGLX_nvidia.so.0) with NVIDIA_DRIVER_CAPABILITIES=graphics, and recent toolkits its
# manifest too; when the library is there but no manifest names it, add the one in the image.
set -eu
manifests=$(grep -ls libGLX_nvidia /etc/vulkan/icd.d/*.json /usr/share/vulkan/icd.d/*.json 2>/dev/null || true)
if [ -z "$manifests" ] && ldconfig -p 2>/dev/null | grep -q 'libGLX_nvidia\.so\.0'; then
  export VK_ADD_DRIVER_FILES="/opt/text2scene/vulkan/nvidia_icd.json${VK_ADD_DRIVER_FILES:+:$VK_ADD_DRIVER_FILES}"
fi
mkdir -p "${XDG_CACHE_HOME:-/tmp}" 2>/dev/null || true
exec "$@"
