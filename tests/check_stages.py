#!/usr/bin/env python3
"""Check that the stylize stages (src/style/stages/stage_*.c) use only services, never one another.

usage: check_stages.py STYLE_SRC_DIR LIBT2S_STYLE_ARCHIVE [--nm NM]
The stages are the rows of STYLE_SRC_DIR/stages.def; their files live in STYLE_SRC_DIR/stages/.
A file stage_<name>.c or stage_<name>_<part>.c belongs to stage <name> (the longest name that
fits); stage_<name>.h is that stage's private header. It fails when
  - a stage file belongs to no stage of stages.def, or lies outside STYLE_SRC_DIR/stages/,
  - a stage file includes another stage's header,
  - an object of one stage needs a symbol that an object of another stage defines (nm on the
    library's members: what one stage leaves undefined must not be defined by another),
  - a stage exports anything but its entry point stz_stage_<name> beyond its own files (a
    global symbol of a stage that none of its own files uses), or lacks the entry point.
Before checking the library, the checker runs itself on a made-up stage set with one violation
of each kind, and fails unless it finds exactly those (so it cannot pass by checking nothing)."""
import os
import re
import subprocess
import sys

ROW = re.compile(r'^\s*T2S_STAGE\(\s*([A-Z_]+)\s*,\s*([a-z_]+)\s*,\s*([01])\s*\)', re.M)
INCLUDE = re.compile(r'^\s*#\s*include\s+"style/(?:stages/)?(stage_[a-z_]+)\.h"', re.M)
GLOBAL_DEF = set("TDBRCGSVW")


def stage_of(file_name, stages):
    """The stage a stage_*.c / stage_*.h file belongs to, or None."""
    base = re.sub(r'\.(c|h)$', '', file_name)
    if not base.startswith("stage_"):
        return None
    rest = base[len("stage_"):]
    fits = [s for s in stages if rest == s or rest.startswith(s + "_")]
    return max(fits, key=len) if fits else None


def parse_nm(text):
    """{member: (defined globals, undefined)} from `nm -A` output of an archive."""
    members = {}
    for line in text.splitlines():
        m = re.match(r'^(?:.*?):([^:]+\.o):\s*(?:[0-9a-fA-F]+)?\s+([A-Za-z])\s+(\S+)$', line)
        if not m:
            continue
        member, kind, sym = m.groups()
        d, u = members.setdefault(member, (set(), set()))
        if kind == "U":
            u.add(sym)
        elif kind in GLOBAL_DEF:
            d.add(sym)
    return members


def violations(stages, sources, members):
    """stages: names; sources: {file name: text} of the stage files; members: parse_nm's."""
    found = []
    own = {}
    for name in sorted(sources):
        st = stage_of(name, stages)
        if st is None:
            found.append(f"{name}: a stage file of no stage in stages.def ({', '.join(stages)})")
            continue
        own[name] = st
        for m in INCLUDE.finditer(sources[name]):
            other = stage_of(m.group(1) + ".h", stages)
            if other is not None and other != st:
                found.append(f"{name}: includes style/stages/{m.group(1)}.h, stage {other}'s header (stage {st} may use services only)")
    by_stage = {}
    for member, (d, u) in members.items():
        src = member[:-2] if member.endswith(".c.o") else member
        if src in own:
            by_stage.setdefault(own[src], []).append((member, d, u))
    for st, objs in sorted(by_stage.items()):
        for other, oobjs in sorted(by_stage.items()):
            if other == st:
                continue
            theirs = set().union(*(d for _, d, _ in oobjs))
            for member, _, u in objs:
                for sym in sorted(u & theirs):
                    found.append(f"{member}: calls {sym}, defined by stage {other} (stage {st} may use services only)")
        defined = set().union(*(d for _, d, _ in objs))
        used_inside = set().union(*(u for _, _, u in objs))
        entry = f"stz_stage_{st}"
        if entry not in defined:
            found.append(f"stage {st}: does not define its entry point {entry}")
        for sym in sorted(defined - used_inside - {entry}):
            found.append(f"stage {st}: exports {sym} (a stage's only export is its entry point {entry})")
    return found


def self_test():
    stages = ["alpha", "alpha_beta", "gamma"]
    sources = {
        "stage_alpha.c": '#include "style/stages/stage_gamma.h"\n',  # another stage's header
        "stage_alpha_search.c": "",
        "stage_alpha_beta.c": "",
        "stage_gamma.c": "",
        "stage_delta.c": "",  # no such stage
    }
    nm = "\n".join([
        "lib.a:stage_alpha.c.o:0000000000000000 T stz_stage_alpha",
        "lib.a:stage_alpha.c.o:                 U alpha_search",  # its own file: fine
        "lib.a:stage_alpha.c.o:                 U gamma_helper",  # another stage's: a violation
        "lib.a:stage_alpha_search.c.o:0000000000000000 T alpha_search",
        "lib.a:stage_alpha_beta.c.o:0000000000000010 T stz_stage_alpha_beta",
        "lib.a:stage_alpha_beta.c.o:0000000000000020 T beta_extra",  # exported, unused: a violation
        "lib.a:stage_gamma.c.o:0000000000000000 T stz_stage_gamma",
        "lib.a:stage_gamma.c.o:0000000000000040 T gamma_helper",  # exported to alpha: counted above and here
        "lib.a:service.c.o:                 U stz_stage_gamma",
    ])
    found = violations(stages, sources, parse_nm(nm))
    want = ["stage_alpha.c: includes", "stage_delta.c: a stage file of no stage",
            "stage_alpha.c.o: calls gamma_helper", "stage alpha_beta: exports beta_extra",
            "stage gamma: exports gamma_helper"]
    ok = len(found) == len(want) and all(any(f.startswith(w) for f in found) for w in want)
    if not ok:
        print("check_stages self-test found:\n  " + "\n  ".join(found))
    return ok


def main(argv):
    if len(argv) < 3:
        print(__doc__)
        return 2
    src, archive, nm = argv[1], argv[2], "nm"
    if "--nm" in argv:
        nm = argv[argv.index("--nm") + 1]
    if not self_test():
        print("check_stages: the self-test on a stage set with known violations found the wrong ones")
        return 1
    with open(os.path.join(src, "stages.def"), encoding="utf-8") as f:
        stages = [m.group(2) for m in ROW.finditer(f.read())]
    sources, misplaced = {}, []
    stage_dir = os.path.join(src, "stages")
    for folder, _, names in sorted(os.walk(src)):
        for name in sorted(names):
            if not re.match(r'^stage_[a-z_]+\.(c|h)$', name):
                continue
            if os.path.normpath(folder) != os.path.normpath(stage_dir):
                misplaced.append(f"{os.path.relpath(os.path.join(folder, name), src)}: a stage file outside stages/")
                continue
            with open(os.path.join(folder, name), encoding="utf-8", errors="replace") as f:
                sources[name] = f.read()
    members = parse_nm(subprocess.run([nm, "-A", archive], check=True, capture_output=True, text=True).stdout)
    found = misplaced + violations(stages, {n: t for n, t in sources.items()}, members)
    checked = sum(1 for m in members if m[:-2] in sources)
    for v in found:
        print(v)
    print(f"check_stages: {len(stages)} stages, {len(sources)} stage files, {checked} stage objects, {len(found)} violations")
    return 1 if found or not stages or checked == 0 else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
