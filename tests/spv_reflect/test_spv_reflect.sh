#!/usr/bin/env bash
# tools/spv_reflect on small shaders: the facts of one that writes its bindings every way a
# shader can (plain store, out argument, atomic, an extended instruction's out operand) and reads the others, and a refusal with a
# message for each interface the runtime cannot bind.
# usage: test_spv_reflect.sh GLSLANG SPV_REFLECT
set -euo pipefail
glslang=$1 tool=$2
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
compile() { "$glslang" -V --target-env vulkan1.2 -o "$tmp/$1.spv" "$here/$1.comp" > /dev/null; }

compile interface
"$tool" "$tmp/interface.spv" t "$tmp/interface.h" "$tmp/interface.facts.h"
grep -q 'const uint32_t t2s_spv_t\[\] = {' "$tmp/interface.h"
want='t2s_spv_t_bindings = 7, t2s_spv_t_write_mask = 0x26, t2s_spv_t_texel_mask = 0x50, t2s_spv_t_image_mask = 0x40, t2s_spv_t_push_bytes = 8'
got=$(grep -o 't2s_spv_t_[a-z_]* = [0-9a-fx]*' "$tmp/interface.facts.h" | paste -sd, | sed 's/,/, /g')
if [ "$got" != "$want" ]; then
  echo "interface.comp: facts '$got', want '$want'"
  exit 1
fi

expect_refusal() { # shader, words the message must contain
  compile "$1"
  if "$tool" "$tmp/$1.spv" "$1" "$tmp/$1.h" "$tmp/$1.facts.h" 2> "$tmp/err"; then
    echo "$1.comp: accepted, want a refusal ($2)"
    exit 1
  fi
  if ! grep -q "$2" "$tmp/err"; then
    echo "$1.comp: message '$(cat "$tmp/err")' lacks '$2'"
    exit 1
  fi
  if [ -e "$tmp/$1.h" ] || [ -e "$tmp/$1.facts.h" ]; then
    echo "$1.comp: refused, but left output behind"
    exit 1
  fi
}
expect_refusal bad_uniform "a uniform buffer"
expect_refusal bad_image_writable "without \`readonly\`"
expect_refusal bad_image_2d "not a texel buffer"
expect_refusal bad_gap "without gaps"
expect_refusal bad_set "outside descriptor set 0"
expect_refusal bad_push_vector "not a 32-bit scalar"
echo "spv_reflect: facts and refusals as expected"
