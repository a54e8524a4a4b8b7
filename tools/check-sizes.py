#!/usr/bin/env python3
"""Size limits of the sources (docs/architecture.md, "Size limits").

No file over MAX_FILE_LINES lines and no function over MAX_FUNCTION_LINES lines,
counted from the line of its signature to its closing brace, lambdas inside a
function counted with it. Folders under EXEMPT (the SDP solver's core, owned apart)
are skipped.

Functions are found with a brace-matching heuristic, not a compiler: comments,
string and character literals (raw strings included) are blanked, then every `{`
opened outside a function whose preceding text ends like a function head
(`...) const {`, `...) -> T {`, `...) : member_(x) {`) and does not start with a
control keyword opens a function. It is exact for this code base's style
(clang-format, Google based); a construct it misreads shows up as a report that
names the line.

Usage: tools/check-sizes.py [--max-file N] [--max-function N] [PATH...]
Exit 0 when every limit holds, 1 otherwise (one line per violation).
"""
import argparse
import os
import re
import sys

MAX_FILE_LINES = 700
MAX_FUNCTION_LINES = 120
SOURCE_DIRS = ["io", "model", "design", "verify", "sweep", "sumo", "cli", "include", "tests", "benchmarks",
               "examples", "tools"]
EXEMPT = [os.path.join("design", "sdp")]
EXTENSIONS = (".cc", ".h", ".cpp", ".hpp")
CONTROL = re.compile(r"^\s*(if|for|while|switch|catch|do|else|try|return|namespace|class|struct|union|enum"
                     r"|extern|template\s*<[^>]*>\s*(class|struct))\b")
HEAD_END = re.compile(r"\)\s*(const|noexcept|override|final|mutable|&|&&|\s)*(->\s*[\w:<>,\s*&]+)?\s*$")
INIT_LIST = re.compile(r"\)\s*(noexcept\s*)?:\s*[\w:]+\s*[({]")


def blank(text):
    """Comments and literals replaced by spaces (newlines kept, so line numbers hold)."""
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
        elif c == "R" and text.startswith('R"', i) and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")):
            m = re.match(r'R"([^(\s]*)\(', text[i:])
            if not m:
                out.append(c)
                i += 1
                continue
            end = text.find(")" + m.group(1) + '"', i)
            j = n if end < 0 else end + len(m.group(1)) + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c in "\"'":
            if c == "'" and i > 0 and text[i - 1].isalnum():  # digit separator 1'000
                out.append(c)
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            j = min(j + 1, n)
            out.append(c + " " * (j - i - 2) + c if j - i >= 2 else c)
            i = j
        else:
            out.append(c)
            i += 1
    return "".join(out)


def functions(text):
    """(name, first line, last line) of every function definition (1-based lines)."""
    code = blank(text)
    code = re.sub(r"^\s*#.*$", lambda m: " " * len(m.group(0)), code, flags=re.M)  # preprocessor lines
    stack, found = [], []  # stack entries: (kind, start line, name)
    head_start = 0  # offset where the text before the next brace starts
    for i, c in enumerate(code):
        if c == ";" and not any(k == "function" for k, _, _ in stack):
            head_start = i + 1
        elif c == "{":
            head = code[head_start:i]
            in_function = any(k == "function" for k, _, _ in stack)
            kind = "block"
            name = ""
            flat = " ".join(head.split())
            if not in_function and flat and not CONTROL.match(flat) and "=" not in flat.split("(")[0]:
                if HEAD_END.search(flat) or INIT_LIST.search(flat):
                    kind = "function"
                    m = re.search(r"([~\w:]+(?:operator\s*\S+)?)\s*\(", flat)
                    name = m.group(1) if m else flat[:40]
            if kind == "function":
                offset = head_start + len(head) - len(head.lstrip())
                start = code.count("\n", 0, offset) + 1
            else:
                start = code.count("\n", 0, i) + 1
            stack.append((kind, start, name))
            head_start = i + 1
        elif c == "}":
            if stack:
                kind, start, name = stack.pop()
                if kind == "function":
                    found.append((name, start, code.count("\n", 0, i) + 1))
            if not any(k == "function" for k, _, _ in stack):
                head_start = i + 1
    return found


def sources(paths):
    for path in paths:
        if os.path.isfile(path):
            yield path
            continue
        for root, dirs, files in os.walk(path):
            dirs[:] = sorted(d for d in dirs if d != "build" and not d.startswith("."))
            for f in sorted(files):
                if f.endswith(EXTENSIONS):
                    yield os.path.join(root, f)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--max-file", type=int, default=MAX_FILE_LINES)
    parser.add_argument("--max-function", type=int, default=MAX_FUNCTION_LINES)
    parser.add_argument("paths", nargs="*")
    args = parser.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    paths = args.paths or [os.path.join(root, d) for d in SOURCE_DIRS if os.path.isdir(os.path.join(root, d))]
    violations = 0
    for path in sources(paths):
        rel = os.path.relpath(path, root)
        if any(rel == e or rel.startswith(e + os.sep) for e in EXEMPT):
            continue
        with open(path, encoding="utf-8", errors="replace") as f:
            text = f.read()
        lines = text.count("\n")
        if lines > args.max_file:
            print(f"{rel}: {lines} lines (limit {args.max_file})")
            violations += 1
        for name, first, last in functions(text):
            if last - first + 1 > args.max_function:
                print(f"{rel}:{first}: {name}: {last - first + 1} lines (limit {args.max_function})")
                violations += 1
    return 1 if violations else 0


if __name__ == "__main__":
    sys.exit(main())
