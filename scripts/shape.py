#!/usr/bin/env python3
"""The house rules on the shape of the code, outside tests: no function over
80 lines, no nesting deeper than five blocks inside a function body.

Usage: python3 scripts/shape.py [ROOT]  (default: the repository). Prints
every function that breaks a rule with its file and line; exits 1 if any.

What counts: the Rust sources under crates/*/src and crates/*/benches,
without `#[cfg(test)]` modules and `tests.rs` files. A function's lines run
from its `fn` line to its closing brace. Its nesting is the deepest brace
level inside its body, the body itself being level 0: `if a { for b { } }`
is 2. Every brace counts (a struct literal or a closure body too), comments,
strings and character literals excepted.
"""

import re
import sys
from pathlib import Path

MAX_LINES = 80
MAX_NESTING = 5


def strip(text: str) -> str:
    """The source with comments, strings and char literals blanked (newlines kept)."""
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
        elif c == "r" and re.match(r'r#*"', text[i:]) and not (i and (text[i - 1].isalnum() or text[i - 1] == "_")):
            hashes = re.match(r"r(#*)\"", text[i:]).group(1)
            end = '"' + hashes
            j = text.find(end, i + 2 + len(hashes))
            j = n if j < 0 else j + len(end)
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            out.append(re.sub(r"[^\n]", " ", text[i : j + 1]))
            i = j + 1
        elif c == "'":
            # A char literal ('a', '\n', '\u{..}') or a lifetime ('a).
            m = re.match(r"'(\\.|\\u\{[0-9a-fA-F]+\}|[^\\'])'", text[i:])
            if m:
                out.append(" " * len(m.group(0)))
                i += len(m.group(0))
            else:
                out.append(c)
                i += 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def without_test_modules(code: str) -> str:
    """Blanks every `#[cfg(test)] mod name { ... }` block."""
    for m in reversed(list(re.finditer(r"#\[cfg\(test\)\]\s*mod\s+\w+\s*\{", code))):
        depth, j = 0, m.end() - 1
        while j < len(code):
            if code[j] == "{":
                depth += 1
            elif code[j] == "}":
                depth -= 1
                if depth == 0:
                    break
            j += 1
        code = code[: m.start()] + re.sub(r"[^\n]", " ", code[m.start() : j + 1]) + code[j + 1 :]
    return code


def functions(code: str):
    """(name, first line, lines, nesting) of every function with a body."""
    for m in re.finditer(r"\bfn\s+(\w+)", code):
        # The body: the first `{` after the signature at bracket depth 0
        # (a `;` first means a declaration without a body).
        j, paren = m.end(), 0
        while j < len(code):
            ch = code[j]
            if ch in "([<":
                paren += 1
            elif ch in ")]>" and paren > 0:
                paren -= 1
            elif ch == ";" and paren == 0:
                j = -1
                break
            elif ch == "{" and paren == 0:
                break
            j += 1
        if j < 0 or j >= len(code):
            continue
        depth, deepest, k = 0, 0, j
        while k < len(code):
            if code[k] == "{":
                depth += 1
                deepest = max(deepest, depth)
            elif code[k] == "}":
                depth -= 1
                if depth == 0:
                    break
            k += 1
        first = code.count("\n", 0, m.start()) + 1
        last = code.count("\n", 0, k) + 1
        yield m.group(1), first, last - first + 1, deepest - 1


def main() -> int:
    root = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent.parent
    files = sorted(
        p
        for pattern in ("crates/*/src/**/*.rs", "crates/*/benches/**/*.rs")
        for p in root.glob(pattern)
        if p.name != "tests.rs"
    )
    bad = 0
    for path in files:
        code = without_test_modules(strip(path.read_text()))
        for name, line, lines, nesting in functions(code):
            rel = path.relative_to(root)
            if lines > MAX_LINES:
                print(f"{rel}:{line}: fn {name} has {lines} lines (at most {MAX_LINES})")
                bad += 1
            if nesting > MAX_NESTING:
                print(f"{rel}:{line}: fn {name} nests {nesting} blocks deep (at most {MAX_NESTING})")
                bad += 1
    print(f"shape: {len(files)} files, {bad} functions break a rule", file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
