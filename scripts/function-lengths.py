#!/usr/bin/env python3
"""Lists functions in library code longer than a limit (default 150 lines).

A rough C++ scanner: a function body is a '{' that follows a ')' (possibly with const,
noexcept, override, an initializer list or a trailing return type between), matched to its
closing brace, with comments and string literals skipped. Lambdas inside a function count
toward it. Usage: scripts/function-lengths.py [--limit N] [FILES or folders...]
"""
import os
import re
import sys

LIBRARY = ["common", "flash", "dataset", "convert", "render", "report", "synth"]
# (file, function) pairs allowed over the limit, each with its reason; none today (the AVX2 kernel
# body, castAvx2, is 38 lines).
EXCEPT = set()


def strip(text):
    """Blanks comments and string/char literals, keeping line breaks."""
    out, i, n = [], 0, len(text)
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
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(c + re.sub(r"[^\n]", " ", text[i + 1:j]) + c)
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def functions(path):
    text = strip(open(path, encoding="utf-8").read())
    depth, stack = 0, []
    for m in re.finditer(r"[{}]", text):
        if m.group() == "{":
            head = text[max(0, m.start() - 400):m.start()]
            is_fn = False
            if depth_kind(stack) != "fn":
                h = head.rstrip()
                h = re.sub(r"\b(const|noexcept|override|final|mutable)\s*$", "", h).rstrip()
                h = re.sub(r"->\s*[\w:<>,\s\*&]+$", "", h).rstrip()
                if h.endswith(")") or re.search(r"\)\s*:\s*[^;{}]*$", head):
                    kw = re.search(r"\b(if|for|while|switch|catch)\s*\([^()]*\)?\s*$", h)
                    is_fn = not kw
            name = ""
            if is_fn:
                k = re.findall(r"([~\w:]+)\s*\(", head)
                name = k[-1] if k else "?"
            stack.append(("fn" if is_fn else "block", m.start(), name))
        elif stack:
            kind, start, name = stack.pop()
            if kind == "fn":
                a = text.count("\n", 0, start) + 1
                b = text.count("\n", 0, m.start()) + 1
                yield name, a, b - a + 1


def depth_kind(stack):
    return "fn" if any(k == "fn" for k, _, _ in stack) else ""


def main(argv):
    limit = 150
    if len(argv) > 1 and argv[1] == "--limit":
        limit = int(argv[2])
        argv = argv[2:]
    roots = argv[1:] or LIBRARY
    files = []
    for r in roots:
        if os.path.isdir(r):
            for d, _, fs in os.walk(r):
                files += [os.path.join(d, f) for f in fs if f.endswith((".cc", ".h"))]
        else:
            files.append(r)
    long_ones = []
    for f in sorted(files):
        for name, line, length in functions(f):
            if length > limit and (os.path.normpath(f), name.split("::")[-1]) not in EXCEPT:
                long_ones.append((length, f, line, name))
    for length, f, line, name in sorted(long_ones, reverse=True):
        print(f"{f}:{line}: {name}: {length} lines")
    print(f"{len(long_ones)} function(s) longer than {limit} lines in {len(files)} files")
    return 1 if long_ones else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
