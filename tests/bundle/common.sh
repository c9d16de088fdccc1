# Sourced by the bundle tests: the bundle that make_bundle.sh pointed OUT/current at.
#   . tests/bundle/common.sh OUT   sets root (the repository), out, src (the bundle folder) and name
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
out=$1
src=$(readlink -f "$out/current" || true)
[ -x "$src/bin/text2scene" ] || { echo "FAIL: no bundle at $out/current (test_deploy_bundle_make)"; exit 1; }
name=$(basename "$src")
