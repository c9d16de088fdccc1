#!/usr/bin/env python3
"""Rewrites the settings table of docs/stylize.md from src/style/settings.def.

usage: tools/settings_table.py [TOOL]   (TOOL: the built text2scene, default build/text2scene)

The table is what `TOOL stylize --print-settings-table` prints, between the lines
<!-- settings table: begin --> and <!-- settings table: end -->; test_host_style_settings fails
while the document holds another one."""
import pathlib
import subprocess
import sys

root = pathlib.Path(__file__).resolve().parent.parent
tool = sys.argv[1] if len(sys.argv) > 1 else str(root / "build" / "text2scene")
doc = root / "docs" / "stylize.md"
begin, end = "<!-- settings table: begin -->\n", "<!-- settings table: end -->\n"
table = subprocess.run([tool, "stylize", "--print-settings-table"], check=True, capture_output=True, text=True).stdout
text = doc.read_text()
if begin not in text or end not in text:
    sys.exit(f"{doc}: no settings table markers")
head, rest = text.split(begin, 1)
_, tail = rest.split(end, 1)
new = head + begin + table + end + tail
if new != text:
    doc.write_text(new)
    print(f"{doc}: settings table rewritten")
else:
    print(f"{doc}: settings table up to date")
