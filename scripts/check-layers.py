#!/usr/bin/python3
"""Fails when an #include crosses a layer upward.

The folder list is the architecture, lowest layer first:

  sgalign/core -> io -> preprocess -> model -> geometry -> matching -> pipeline -> eval
  sgalign/generator, sgalign/dataset   the benchmark: on io and preprocess, for eval and tools
  proto/     the API: generated code (sgalign/v1, sgalign/internal) and its scene conversion
  service/   on sgalign/pipeline and below, and proto       worker/  on service/
  client/    the service client: proto, client/, and sgalign/core and io to read its inputs
  tools/     the offline commands: anything in sgalign/

A library folder may include itself and what RULES lists for it; tests/, benchmarks/ and fuzz/
may include anything, and nothing else may include them, except tests/support (the synthetic
scenes), which only tests and benchmarks use. Every include is written from the repository
root ("sgalign/core/status.h"), so its folder is its layer.

  /usr/bin/python3 scripts/check-layers.py [ROOT]

Exit status 1, with one line per offending include (file:line, the include, the rule), when
any include breaks the rules; 0 otherwise. Standard library only.
"""

import os
import re
import sys

# Layers of the method's library, lowest first: each may include itself and those before it.
LIBRARY = [
    "sgalign/core",
    "sgalign/io",
    "sgalign/preprocess",
    "sgalign/model",
    "sgalign/geometry",
    "sgalign/matching",
    "sgalign/pipeline",
]
BENCHMARK = ["sgalign/generator", "sgalign/dataset"]
GENERATED_PROTO = ["sgalign/v1", "sgalign/internal"]  # protoc's output, from the build folder


def below(layer):
    """The library layers up to and including `layer`."""
    return LIBRARY[: LIBRARY.index(layer) + 1]


# Folder of the including file -> the folders it may include.
RULES = {layer: below(layer) for layer in LIBRARY}
for layer in BENCHMARK:
    RULES[layer] = below("sgalign/preprocess") + BENCHMARK
RULES["sgalign/eval"] = LIBRARY + BENCHMARK + ["sgalign/eval"]
RULES["proto"] = ["proto", "sgalign/core"] + GENERATED_PROTO
RULES["service"] = ["service"] + LIBRARY + GENERATED_PROTO + ["proto"]
RULES["worker"] = ["worker", "service"] + LIBRARY + GENERATED_PROTO + ["proto"]
# The service client reads and writes scene files (sgalign/io) and talks to the API only.
RULES["client"] = ["client", "proto", "sgalign/core", "sgalign/io"] + GENERATED_PROTO
RULES["tools"] = ["tools"] + LIBRARY + BENCHMARK + ["sgalign/eval"]
RULES["tests/support"] = ["tests/support"] + LIBRARY

# The one place that composes both kinds of subcommand into the `sgalign` program.
EXCEPTIONS = {("client/sgalign_main.cpp", "tools/commands.h")}

# Folders whose includes are not checked, and which no library folder may include.
UNCHECKED = ["tests", "benchmarks", "fuzz"]

# Every folder an include can name, longest first so that sgalign/core wins over sgalign.
KNOWN = sorted(set(RULES) | set(GENERATED_PROTO) | set(UNCHECKED) | {"tests/support"},
               key=len, reverse=True)

SOURCE_SUFFIXES = (".h", ".hpp", ".cpp", ".cc", ".inc")
INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]')


def folder_of(path):
    """The known folder that `path` (relative to the root) lies in, or None."""
    for folder in KNOWN:
        if path == folder or path.startswith(folder + "/"):
            return folder
    return None


def check(root):
    problems = []
    for top in sorted(set(f.split("/")[0] for f in RULES)):
        for dirpath, dirnames, filenames in os.walk(os.path.join(root, top)):
            dirnames.sort()
            for name in sorted(filenames):
                if not name.endswith(SOURCE_SUFFIXES):
                    continue
                path = os.path.relpath(os.path.join(dirpath, name), root).replace(os.sep, "/")
                layer = folder_of(path)
                if layer not in RULES:
                    continue
                allowed = RULES[layer]
                with open(os.path.join(root, path), encoding="utf-8", errors="replace") as f:
                    for number, line in enumerate(f, 1):
                        match = INCLUDE.match(line)
                        if not match:
                            continue
                        included = match.group(1)
                        target = folder_of(included)
                        if target is None or target in allowed:
                            continue  # a system or third-party header, or an allowed one
                        if (path, included) in EXCEPTIONS:
                            continue
                        problems.append(f'{path}:{number}: #include "{included}": {layer} may '
                                        f"include only {', '.join(allowed)}, not {target}")
    return problems


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..")
    root = os.path.abspath(root)
    problems = check(root)
    for p in problems:
        print(f"layer violation: {p}", file=sys.stderr)
    if problems:
        print(f"check-layers: {len(problems)} include(s) break the layer rules: move a shared "
              "type down to the lowest layer that needs it, an options translation into "
              "sgalign/pipeline", file=sys.stderr)
        return 1
    print("check-layers: every include points down the layers")
    return 0


if __name__ == "__main__":
    sys.exit(main())
