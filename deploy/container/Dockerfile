# text2scene on Debian 12 with the Vulkan loader, for NVIDIA GPUs through NVIDIA's container
# runtime (and Mesa's lavapipe as the CPU fallback). Build from the repository root:
#   docker build -f deploy/container/Dockerfile -t text2scene .
# Run on a GPU host with the NVIDIA Container Toolkit:
#   docker run --rm --gpus all -v /shared:/data text2scene batch /data/jobs.json
#
# How the driver's Vulkan ICD gets in: the driver is not in the image; the toolkit mounts the
# host's user-space driver into the container for the capabilities in
# NVIDIA_DRIVER_CAPABILITIES. Vulkan needs "graphics" (libGLX_nvidia.so.0, which is the Vulkan
# ICD, and libnvidia-glvkspirv); "compute" and "utility" add CUDA and nvidia-smi. Toolkit 1.12
# and later also mount the ICD manifest (nvidia_icd.json) into /etc/vulkan/icd.d; for older
# ones, and runtimes that skip it, entrypoint.sh points the loader at the manifest shipped here
# (VK_ADD_DRIVER_FILES) when the driver library is present but no manifest names it.
# `text2scene info` in the container lists the devices it sees.
FROM debian:12

ENV DEBIAN_FRONTEND=noninteractive
# the loader, its ICD search and the tools to look at it (bootstrap.sh adds the rest of tools/deps.txt)
RUN apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends ca-certificates libvulkan1 vulkan-tools libglvnd0 libegl1 \
 && rm -rf /var/lib/apt/lists/*

WORKDIR /opt/text2scene/src
COPY . .
RUN tools/bootstrap.sh \
 && install -m 0755 build/text2scene /usr/local/bin/text2scene \
 && rm -rf build/node /var/lib/apt/lists/*

COPY deploy/container/nvidia_icd.json /opt/text2scene/vulkan/nvidia_icd.json
COPY deploy/container/entrypoint.sh /usr/local/bin/text2scene-entrypoint
ENV NVIDIA_VISIBLE_DEVICES=all \
    NVIDIA_DRIVER_CAPABILITIES=compute,utility,graphics \
    XDG_CACHE_HOME=/var/cache/text2scene
WORKDIR /data
ENTRYPOINT ["/usr/local/bin/text2scene-entrypoint"]
CMD ["text2scene", "--help"]
