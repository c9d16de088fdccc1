#!/usr/bin/env python3
"""Check every #include "<layer>/..." under src/ against the allowed layer graph.

usage: check_layers.py SRC_DIR LAYER=DEP,DEP ... [--ref-headers H,H] [--ref-users REGEX]
The graph comes from CMakeLists.txt (T2S_LAYER_DEPS_*), the same one the libraries link by.
A file anywhere under src/<layer>/ (its subfolders too) may include its own layer's headers and
those of the layers it depends on. The headers of reference code (t2s_ref) may be included only by files matching
--ref-users (the reference sources themselves and `bench`). Before checking the tree, the
checker runs itself on a small tree with one upward include and one reference include, and
fails unless it reports both (so it cannot pass by checking nothing)."""
import os
import re
import sys
import tempfile

INCLUDE = re.compile(r'^\s*#\s*include\s+"([a-z_]+)/([^"]+)"', re.M)


def sources_under(folder):
    """Every file below folder, as paths relative to it (a layer's rooms are subfolders)."""
    for sub, _, names in os.walk(folder):
        for name in names:
            yield os.path.relpath(os.path.join(sub, name), folder)


def violations(src, deps, ref_headers, ref_users):
    found = []
    checked = 0
    for layer in sorted(deps):
        folder = os.path.join(src, layer)
        if not os.path.isdir(folder):
            continue
        for name in sorted(sources_under(folder)):
            if not re.search(r'\.(c|h|cpp|def)$', name):
                continue
            rel = f"{layer}/{name}"
            with open(os.path.join(folder, name), encoding="utf-8", errors="replace") as f:
                text = f.read()
            for m in INCLUDE.finditer(text):
                target, header = m.group(1), m.group(2)
                checked += 1
                if target not in deps:
                    continue  # not a layer (e.g. a generated folder)
                if target != layer and target not in deps[layer]:
                    found.append(f"src/{rel}: includes {target}/{header}, but {layer} may use only "
                                 f"{', '.join(deps[layer]) or 'nothing below it'}")
                if f"{target}/{header}" in ref_headers and not re.search(ref_users, rel):
                    found.append(f"src/{rel}: includes reference code {target}/{header} "
                                 f"(t2s_ref: tests and bench only)")
    return found, checked


def self_test(deps, ref_headers, ref_users):
    ref = sorted(ref_headers)[0]
    low, high = "core", ref.split("/")[0]  # high: the layer of a reference header, above core
    with tempfile.TemporaryDirectory() as tmp:
        for layer in (low, high):
            os.makedirs(os.path.join(tmp, layer))
        os.makedirs(os.path.join(tmp, low, "room"))  # a violation in a subfolder counts too
        with open(os.path.join(tmp, low, "room", "x.c"), "w") as f:
            f.write(f'#include "{high}/y.h"\n')
        with open(os.path.join(tmp, high, "y.c"), "w") as f:
            f.write(f'#include "{ref}"\n#include "{low}/x.h"\n')
        found, _ = violations(tmp, {low: deps[low], high: deps[high]}, ref_headers, ref_users)
    return len(found) == 2


def main(argv):
    src, deps, ref_headers, ref_users = argv[1], {}, set(), r"$^"
    args = iter(argv[2:])
    for a in args:
        if a == "--ref-headers":
            ref_headers = set(h for h in next(args).split(",") if h)
        elif a == "--ref-users":
            ref_users = next(args)
        else:
            layer, _, d = a.partition("=")
            deps[layer] = [x for x in d.split(",") if x]
    if not self_test(deps, ref_headers, ref_users):
        print("check_layers: the self-test on a tree with known violations found the wrong count")
        return 1
    found, checked = violations(src, deps, ref_headers, ref_users)
    for v in found:
        print(v)
    print(f"check_layers: {checked} includes in {len(deps)} layers, {len(found)} violations")
    return 1 if found or checked == 0 else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
