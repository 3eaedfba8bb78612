#!/usr/bin/env python3
"""Size of the alignment's decision code: the pose search (all of it) and the registration's
order of work (AlignmentPipeline::Register and RegisterAligned).

Counts code lines (not blank, not only a comment) and, per function, its lines from the signature
to the closing brace. Exits 1 when the code is 400 lines or more or a function is over 60 lines.

    /usr/bin/python3 scripts/decision-code-size.py
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
# file -> the functions that count (None: the whole file)
PARTS = {
    "sgalign/pipeline/pose_search.cpp": None,
    "sgalign/pipeline/alignment_pipeline.cpp": ["Register", "RegisterAligned"],
}
MAX_LINES = 400
MAX_FUNCTION = 60


def is_code(line):
    s = line.strip()
    return bool(s) and not s.startswith("//")


def functions(lines):
    """(name, first line, last line) of every function definition, by brace matching."""
    out = []
    i = 0
    head = re.compile(r"^\s*(?:[\w:<>,&*\s]+?\s)?[&*]?(\w+)\((?!.*;\s*$)")
    while i < len(lines):
        m = head.match(lines[i])
        if not m or m.group(1) in ("if", "for", "while", "switch", "return") or lines[i].startswith(" " * 4):
            i += 1
            continue
        # the definition's body: the first '{' before any ';' at depth 0
        j, depth, opened = i, 0, False
        text_end = None
        while j < len(lines):
            code = lines[j].split("//")[0]
            for ch in code:
                if ch == "{":
                    depth += 1
                    opened = True
                elif ch == "}":
                    depth -= 1
            if not opened and code.rstrip().endswith(";"):
                break
            if opened and depth == 0:
                text_end = j
                break
            j += 1
        if text_end is not None:
            out.append((m.group(1), i, text_end))
            i = text_end + 1
        else:
            i = j + 1
    return out


def main():
    total = 0
    longest = []
    for rel, names in PARTS.items():
        lines = (ROOT / rel).read_text().splitlines()
        found = functions(lines)
        if names is None:
            count = sum(is_code(l) for l in lines)
            chosen = found
        else:
            chosen = [f for f in found if f[0] in names]
            missing = set(names) - {f[0] for f in chosen}
            if missing:
                sys.exit(f"{rel}: no definition of {', '.join(sorted(missing))}")
            count = sum(is_code(l) for _, a, b in chosen for l in lines[a : b + 1])
        total += count
        print(f"{rel}: {count} code lines" + ("" if names is None else f" ({', '.join(names)})"))
        for name, a, b in chosen:
            longest.append((b - a + 1, f"{rel}:{a + 1} {name}"))
    longest.sort(reverse=True)
    print(f"total: {total} code lines (limit {MAX_LINES})")
    for n, where in longest[: 3 if "-v" not in sys.argv else None]:
        print(f"  {n:3d} lines  {where}")
    over = [w for n, w in longest if n > MAX_FUNCTION]
    if total >= MAX_LINES or over:
        print("over the limits: " + ", ".join(over or ["total"]))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
