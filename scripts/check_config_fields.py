#!/usr/bin/env python3
"""Lists options fields that src/pipeline/config.cpp does not serialise, and config keys that
docs/config.md does not document.

Every struct with a `fields(V& v, Struct& o)` list in config.cpp is compared with its declaration
in include/charanim/**. Run it after adding an options field: a field missing from the list is
neither saved by --save-config nor accepted by --config.

With --docs BINARY [PICTURE], it also runs `BINARY animate PICTURE --format null --save-config`
and lists every leaf key of the saved file (dotted: `writer.gif.palette`) that docs/config.md does
not name in backquotes. Without PICTURE the input is a file that does not exist: the config is
saved before the input is read.

Exit 1 when something is missing.
"""
import glob
import json
import os
import re
import subprocess
import sys
import tempfile

root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
src = open(os.path.join(root, "src/pipeline/config.cpp")).read()
listed = {}
for m in re.finditer(r"template <class V> void fields\(V& v, (\w+)& o\) \{(.*?)\}\n", src, re.S):
    listed[m.group(1)] = set(re.findall(r"o\.(\w+)\)", m.group(2)))
headers = "".join(open(f).read() for f in glob.glob(os.path.join(root, "include/charanim/**/*.hpp"), recursive=True))
# Fields that are set from another key rather than saved, each with the reason.
derived = {
    "MlsOptions.transform": "set from `warp` (mls-rigid, mls-similarity, mls-affine)",
}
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
        if "%s.%s" % (name, f) in derived:
            continue
        print("%s.%s is not in config.cpp" % (name, f))
        problems += 1
    for f in sorted(fields - declared):
        print("%s.%s is in config.cpp but not declared" % (name, f))
        problems += 1
print("%d structs checked, %d problems" % (len(listed), problems))


def leaf_keys(obj, prefix=""):
    for key, value in obj.items():
        if isinstance(value, dict):
            yield from leaf_keys(value, prefix + key + ".")
        else:
            yield prefix + key


def undocumented_keys(binary, picture):
    docs = open(os.path.join(root, "docs/config.md"), encoding="utf-8").read()
    documented = set(re.findall(r"`([\w.]+)`", docs))
    with tempfile.TemporaryDirectory() as tmp:
        saved = os.path.join(tmp, "config.json")
        picture = picture or os.path.join(tmp, "missing.png")
        subprocess.run([binary, "animate", picture, "--format", "null", "-q", "--save-config", saved],
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if not os.path.exists(saved):
            print("%s animate … --save-config wrote nothing" % binary)
            return None
        keys = list(leaf_keys(json.load(open(saved))))
    missing = [k for k in keys if k not in documented]
    for k in missing:
        print("%s is not in docs/config.md" % k)
    print("%d keys saved, %d not documented" % (len(keys), len(missing)))
    return missing


if "--docs" in sys.argv:
    k = sys.argv.index("--docs")
    args = sys.argv[k + 1 :]
    if not args:
        sys.exit("usage: check_config_fields.py [--docs BINARY [PICTURE]]")
    missing = undocumented_keys(args[0], args[1] if len(args) > 1 else None)
    if missing is None or missing:
        problems += 1
sys.exit(1 if problems else 0)
