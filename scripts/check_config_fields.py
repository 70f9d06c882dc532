#!/usr/bin/env python3
"""Lists options fields that src/pipeline/config.cpp does not serialise.

Every struct with a `fields(V& v, Struct& o)` list in config.cpp is compared with its declaration
in include/charanim/**. Run it after adding an options field: a field missing from the list is
neither saved by --save-config nor accepted by --config. Exit 1 when something is missing.
"""
import glob
import os
import re
import sys

root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
src = open(os.path.join(root, "src/pipeline/config.cpp")).read()
listed = {}
for m in re.finditer(r"template <class V> void fields\(V& v, (\w+)& o\) \{(.*?)\}\n", src, re.S):
    listed[m.group(1)] = set(re.findall(r"o\.(\w+)\)", m.group(2)))
headers = "".join(open(f).read() for f in glob.glob(os.path.join(root, "include/charanim/**/*.hpp"), recursive=True))
problems = 0
for name, fields in sorted(listed.items()):
    m = re.search(r"struct %s \{(.*?)\n\};" % name, headers, re.S)
    if not m:
        print("%s: declaration not found" % name)
        problems += 1
        continue
    declared = set()
    for line in m.group(1).split("\n"):
        line = line.split("//")[0].strip()
        if not line.endswith(";") or "(" in line:
            continue
        d = re.match(r".*?(\w+)\s*(=.*)?;$", line)
        if d:
            declared.add(d.group(1))
    for f in sorted(declared - fields):
        print("%s.%s is not in config.cpp" % (name, f))
        problems += 1
    for f in sorted(fields - declared):
        print("%s.%s is in config.cpp but not declared" % (name, f))
        problems += 1
print("%d structs checked, %d problems" % (len(listed), problems))
sys.exit(1 if problems else 0)
