#!/usr/bin/env python3
"""Lists every function in src/ and apps/ whose body is longer than MAX_LINES lines.

A function is a brace block whose header (the text since the previous `;`, `{` or `}`) ends in a
parameter list, optionally followed by qualifiers (const, noexcept, override, -> type, a member
initialiser list). Blocks opened by namespace, class, struct, union, enum, an `= {...}`
initialiser, or a control statement (if, for, while, switch, catch, do, else, try) are not
functions: a function's length counts everything between its braces, lambdas and nested blocks
included. Comments, string and character literals are blanked before the scan.

Usage: scripts/check_function_length.py [--max N] [ROOT]
Exit 1 when a function over the limit is not in ALLOWED below (each entry keeps its reason).
"""
import os
import re
import sys

MAX_LINES = 100

# "path:function": one line of why it stays long.
ALLOWED = {
}

CONTROL = {"if", "for", "while", "switch", "catch", "do", "else", "try", "return", "sizeof",
           "decltype", "alignof", "requires", "static_assert", "noexcept"}
INIT_LIST = re.compile(r"\)\s*(const\s*)?(noexcept\s*)?:(?!:).*\w\s*$")


def blank(text):
    """Comments and literals replaced by spaces, newlines kept (line numbers stay right)."""
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == 'R' and text.startswith('R"', i) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == '_')):
            m = re.match(r'R"([^(\s]*)\(', text[i:])
            if not m:
                out.append(c)
                i += 1
                continue
            end = text.find(")" + m.group(1) + '"', i)
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append('""' + re.sub(r"[^\n]", " ", text[i + 2:j]))
            i = j
        elif c in "\"'":
            # A ' between digits is a digit separator (1'000), not a character literal.
            if c == "'" and i > 0 and text[i - 1].isalnum() and i + 1 < n and text[i + 1].isalnum():
                out.append(" ")
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            j = min(j + 1, n)
            out.append(c + " " * max(0, j - i - 2) + (c if j - i >= 2 else ""))
            i = j
        else:
            out.append(c)
            i += 1
    return "".join(out)


def strip_preprocessor(text):
    lines = text.split("\n")
    out, cont = [], False
    for line in lines:
        if cont or line.lstrip().startswith("#"):
            cont = line.rstrip().endswith("\\")
            out.append("")
        else:
            out.append(line)
    return "\n".join(out)


def function_name(header):
    """The function's name when `header` (text before a `{`) opens a function body, else None."""
    h = " ".join(header.split())
    # namespace, class, struct, union, enum, `= {` initialisers and the like never end in ')'
    # once qualifiers are dropped; a type whose header does is still refused here.
    if re.match(r"^(template\s*<.*>\s*)?(class|struct|union|enum|namespace)\b[^(]*$", h):
        return None
    # Drop a member-initialiser list: `) : a_(x), b_{y}` (the header's last top-level ') :').
    depth = 0
    cut = None
    for k, ch in enumerate(h):
        if ch == "(":
            depth += 1
        if ch == ")":
            depth -= 1
        if ch == ":" and depth == 0 and k > 0 and h[k - 1] != ":" and (k + 1 >= len(h) or h[k + 1] != ":"):
            prev = h[:k].rstrip()
            if prev.endswith(")") or prev.endswith("noexcept") or prev.endswith("const"):
                cut = k
                break
    if cut is not None:
        h = h[:cut].rstrip()
    # Trailing qualifiers and a trailing return type.
    h = re.sub(r"\s*->\s*[\w:<>,\s*&]+$", "", h)
    while True:
        m = re.search(r"\s*\b(const|noexcept|override|final|volatile|mutable|&&|&)\s*$", h)
        if not m:
            break
        h = h[:m.start()]
    h = re.sub(r"\s*noexcept\s*\(.*\)$", "", h)
    if not h.endswith(")"):
        return None
    # Find the matching '(' of the final ')'.
    depth = 0
    for k in range(len(h) - 1, -1, -1):
        if h[k] == ")":
            depth += 1
        elif h[k] == "(":
            depth -= 1
            if depth == 0:
                before = h[:k].rstrip()
                break
    else:
        return None
    if before.endswith("]"):
        return None  # a lambda at namespace scope (an initialiser)
    m = re.search(r"([\w:]*operator\s*(\(\s*\)|[^\w\s(]+|\s\w+))$", before) or re.search(
        r"(~?[\w:]+)\s*(<[^()]*>)?$", before)
    if not m:
        return None
    name = m.group(1)
    last = name.split("::")[-1]
    if last in CONTROL or not before[: m.start()].strip() and last in CONTROL:
        return None
    if re.search(r"(^|\s)(=|return)\s*$", before[: m.start()]):
        return None  # `x = f(...) {` cannot happen; `auto v = T(...)` followed by a block
    return name


def scan(path, text):
    code = strip_preprocessor(blank(text))
    found = []
    stack = []  # (kind, name, start_line)
    last_stop = 0
    line = 1
    for i, ch in enumerate(code):
        if ch == "\n":
            line += 1
        elif ch == "{":
            in_function = any(k == "function" for k, _, _ in stack)
            kind, name = "block", None
            if stack and stack[-1][0] == "init":
                kind = "init"  # braces inside a member initialiser: b_{T{x}}
            elif not in_function:
                header = code[last_stop:i]
                name = function_name(header)
                kind = "function" if name else "block"
                if not name and INIT_LIST.search(" ".join(header.split())):
                    kind = "init"  # `) : a_(x), b_{` — the body's `{` comes after
            stack.append((kind, name, line))
            if kind != "init":
                last_stop = i + 1
        elif ch == "}":
            if stack:
                kind, name, start = stack.pop()
                if kind == "function":
                    found.append((name, start, line, line - start + 1))
                if kind == "init":
                    continue
            last_stop = i + 1
        elif ch == ";":
            last_stop = i + 1
    return found


def main(argv):
    limit = MAX_LINES
    args = list(argv)
    if "--max" in args:
        k = args.index("--max")
        limit = int(args[k + 1])
        del args[k : k + 2]
    root = args[0] if args else os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    root = os.path.abspath(root)
    long_ones, allowed_seen = [], []
    for top in ("src", "apps"):
        for folder, _, files in os.walk(os.path.join(root, top)):
            for f in sorted(files):
                if not f.endswith((".cpp", ".cc", ".hpp", ".h")):
                    continue
                path = os.path.join(folder, f)
                rel = os.path.relpath(path, root)
                with open(path, encoding="utf-8", errors="replace") as fh:
                    text = fh.read()
                for name, start, end, length in scan(rel, text):
                    if length > limit:
                        key = "%s:%s" % (rel, name)
                        (allowed_seen if key in ALLOWED else long_ones).append((rel, start, name, length))
    for rel, start, name, length in sorted(allowed_seen):
        print("%s:%d: %s is %d lines (allowed: %s)" % (rel, start, name, length, ALLOWED["%s:%s" % (rel, name)]))
    for rel, start, name, length in sorted(long_ones):
        print("%s:%d: %s is %d lines (over %d)" % (rel, start, name, length, limit))
    print("%d function(s) over %d lines, %d of them allowed" % (len(long_ones) + len(allowed_seen), limit, len(allowed_seen)))
    return 1 if long_ones else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
