# The environment of a bundle's programs (tools/bundle.sh), sourced with T2S_BUNDLE set to the
# bundle's folder by its launcher (text2scene) and by gpu-check.sh. POSIX sh. It changes nothing
# the caller set; T2S_BUNDLE_VERBOSE=1 says on stderr what it chose (gpu-check.sh sets it).
#
# The libraries: bin/text2scene and tests/* find the bundle's lib/ by their RUNPATH
# ($ORIGIN/../lib); host drivers load the host's own libraries, which the bundle never shadows.
# 1. The Vulkan loader: the host's when the dynamic linker knows one (ldconfig -p, else the usual
#    folders), else the bundle's lib/vulkan/libvulkan.so.1 (Debian 12's 1.3.239) through
#    LD_LIBRARY_PATH. T2S_BUNDLE_LOADER=bundle or host forces the choice.
# 2. NVIDIA's Vulkan driver: nothing to do when VK_DRIVER_FILES or VK_ICD_FILENAMES is set, or when
#    a manifest in the loader's own folders (/etc/vulkan/icd.d, /usr/share/vulkan/icd.d, ...)
#    names it. NVIDIA's container runtime mounts the driver under /usr/local/nvidia, its manifest
#    in share/vulkan/icd.d or etc/vulkan/icd.d there: such a manifest is added (VK_ADD_DRIVER_FILES).
#    Where only the driver library libGLX_nvidia.so.0 is there, the bundle's
#    share/vulkan/icd.d/nvidia_icd.json names it, and the library's folder goes on LD_LIBRARY_PATH
#    when the dynamic linker does not know it. A loader older than 1.3.207 ignores
#    VK_ADD_DRIVER_FILES: it is given VK_ICD_FILENAMES (NVIDIA's manifest only) instead.

# once per process tree: the launcher run from gpu-check.sh finds it done
if [ "${T2S_BUNDLE_ENV:-}" != "$T2S_BUNDLE" ]; then
T2S_BUNDLE_ENV=$T2S_BUNDLE; export T2S_BUNDLE_ENV

_t2s_say() { [ -z "${T2S_BUNDLE_VERBOSE:-}" ] || echo "bundle: $*" >&2; }
_t2s_ldconfig() { { ldconfig -p || /sbin/ldconfig -p; } 2>/dev/null; }
# the path of a library the dynamic linker would find by soname ($1), or nothing
_t2s_host_lib() {
  _t2s_p=$(_t2s_ldconfig | awk -v n="$1" '$1 == n && /x86-64|x86_64|64bit/ {print $NF; exit}')
  if [ -z "$_t2s_p" ]; then
    _t2s_ifs=$IFS IFS=:
    for _t2s_d in ${LD_LIBRARY_PATH:-} /lib/x86_64-linux-gnu /usr/lib/x86_64-linux-gnu /lib64 /usr/lib64 /lib /usr/lib; do
      [ -n "$_t2s_d" ] && [ -e "$_t2s_d/$1" ] && { _t2s_p=$_t2s_d/$1; break; }
    done
    IFS=$_t2s_ifs
  fi
  echo "$_t2s_p"
}
_t2s_prepend_ld() { LD_LIBRARY_PATH=$1${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}; export LD_LIBRARY_PATH; }

# 1. the loader
_t2s_loader=$(_t2s_host_lib libvulkan.so.1)
case "${T2S_BUNDLE_LOADER:-}" in
  bundle) _t2s_loader="" ;;
  host) [ -n "$_t2s_loader" ] || echo "bundle: T2S_BUNDLE_LOADER=host, but this system has no libvulkan.so.1" >&2 ;;
esac
if [ -n "$_t2s_loader" ]; then
  _t2s_say "Vulkan loader: the host's, $(readlink -f "$_t2s_loader")"
  _t2s_loader_version=$(readlink -f "$_t2s_loader" | sed -n 's/.*libvulkan\.so\.1\.\([0-9]*\.[0-9]*\).*/1.\1/p')
else
  _t2s_prepend_ld "$T2S_BUNDLE/lib/vulkan"
  _t2s_say "Vulkan loader: the bundle's (the host has none), $T2S_BUNDLE/lib/vulkan/libvulkan.so.1"
  _t2s_loader_version=1.3.239
fi

# 2. NVIDIA's driver
_t2s_add_driver() { # a manifest the loader should read besides its own folders
  if [ -n "$_t2s_loader_version" ] && [ "$(printf '%s\n1.3.207\n' "$_t2s_loader_version" | sort -t. -k1,1n -k2,2n -k3,3n | head -1)" != 1.3.207 ]; then
    VK_ICD_FILENAMES=$1${VK_ICD_FILENAMES:+:$VK_ICD_FILENAMES}; export VK_ICD_FILENAMES
    _t2s_say "NVIDIA driver: $1 (VK_ICD_FILENAMES: loader $_t2s_loader_version predates VK_ADD_DRIVER_FILES)"
  else
    VK_ADD_DRIVER_FILES=$1${VK_ADD_DRIVER_FILES:+:$VK_ADD_DRIVER_FILES}; export VK_ADD_DRIVER_FILES
    _t2s_say "NVIDIA driver: $1 (VK_ADD_DRIVER_FILES)"
  fi
}
if [ -n "${VK_DRIVER_FILES:-}${VK_ICD_FILENAMES:-}" ]; then
  _t2s_say "Vulkan drivers: as VK_DRIVER_FILES / VK_ICD_FILENAMES say (${VK_DRIVER_FILES:-}${VK_ICD_FILENAMES:-})"
else
  _t2s_known=""
  _t2s_ifs=$IFS IFS=:
  for _t2s_d in "${XDG_CONFIG_HOME:-${HOME:-/nonexistent}/.config}" ${XDG_CONFIG_DIRS:-/etc/xdg} /etc /usr/local/etc \
                "${XDG_DATA_HOME:-${HOME:-/nonexistent}/.local/share}" ${XDG_DATA_DIRS:-/usr/local/share:/usr/share}; do
    for _t2s_m in "$_t2s_d"/vulkan/icd.d/*.json; do
      [ -f "$_t2s_m" ] && grep -qi nvidia "$_t2s_m" && _t2s_known=$_t2s_m
    done
  done
  IFS=$_t2s_ifs
  if [ -n "$_t2s_known" ]; then
    _t2s_say "NVIDIA driver: $_t2s_known (in the loader's own folders)"
  else
    _t2s_m=""
    for _t2s_f in /usr/local/nvidia/share/vulkan/icd.d/*.json /usr/local/nvidia/etc/vulkan/icd.d/*.json; do
      [ -f "$_t2s_f" ] && _t2s_m=$_t2s_f && break
    done
    _t2s_lib=$(_t2s_host_lib libGLX_nvidia.so.0)
    if [ -z "$_t2s_lib" ]; then
      for _t2s_d in /usr/local/nvidia/lib64 /usr/local/nvidia/lib; do
        [ -e "$_t2s_d/libGLX_nvidia.so.0" ] && { _t2s_lib=$_t2s_d/libGLX_nvidia.so.0; _t2s_prepend_ld "$_t2s_d"; break; }
      done
    fi
    if [ -n "$_t2s_m" ]; then _t2s_add_driver "$_t2s_m"
    elif [ -n "$_t2s_lib" ]; then _t2s_add_driver "$T2S_BUNDLE/share/vulkan/icd.d/nvidia_icd.json"
    else _t2s_say "NVIDIA driver: none here (no manifest names it, no libGLX_nvidia.so.0)"
    fi
  fi
fi
unset _t2s_p _t2s_d _t2s_m _t2s_f _t2s_ifs _t2s_lib _t2s_known _t2s_loader _t2s_loader_version
unset -f _t2s_say _t2s_ldconfig _t2s_host_lib _t2s_prepend_ld _t2s_add_driver
fi
