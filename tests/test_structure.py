#!/usr/bin/env python3
"""The layout rules of docs/architecture.md, checked on the source tree (ctest: Structure.*).

    test_structure.py SOURCE_DIR [CHECK]

Each check prints what breaks its rule (file:line) and the script exits 1 if any does. The checks
are exact greps and a brace count over files written in the project's style (function bodies open
with `{` alone in column 0 and close with `}` alone in column 0; .clang-format keeps it so), so a
rule broken anywhere is found; a rule's exceptions are listed beside it with the reason.
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
ONLY = sys.argv[2] if len(sys.argv) > 2 else None
CODE = ("include", "kernels", "host", "tests", "bench")


def sources(*dirs, suffixes=(".cpp", ".hpp")):
    for d in dirs:
        for p in sorted((ROOT / d).rglob("*")):
            if p.suffix in suffixes and p.is_file():
                yield p


def rel(p):
    return p.relative_to(ROOT).as_posix()


def lines(p):
    return p.read_text(encoding="utf-8").split("\n")


def code_of(line):
    """The line without its // comment."""
    return line.split("//", 1)[0]


def include_is_kernel_api_only():
    """include/cakeflow/ declares the kernel API: no header there includes a host header, and no
    class, struct or function declared there is defined in host/."""
    bad = []
    names = set()
    for h in sources("include"):
        for n, line in enumerate(lines(h), 1):
            m = re.match(r'\s*#include\s+"([^"]+)"', line)
            if m and not m.group(1).startswith("cakeflow/"):
                bad.append(f"{rel(h)}:{n}: includes {m.group(1)} (not a kernel API header)")
            for m in re.finditer(r"^\s*(?:class|struct)\s+(\w+)\s*(?:final\s*)?[:{]", line):
                names.add(m.group(1))
    for f in sources("host"):
        for n, line in enumerate(lines(f), 1):
            for name in names:
                if re.match(rf"^[\w:<>,\s\*&]*\b{name}::~?\w+\s*\(", line):
                    bad.append(f"{rel(f)}:{n}: defines a member of {name}, declared in include/cakeflow")
            if re.match(r"^[\w:<>,\s\*&]*\bkernels::\w+\s*\(.*\)\s*$", line) and not line.startswith(" "):
                bad.append(f"{rel(f)}:{n}: defines a kernel (kernels::) in host/")
    return bad


def laws_are_included_from_the_api():
    """No file outside kernels/ includes "../kernels/...": the point laws live in include/cakeflow/laws/."""
    bad = []
    for f in sources(*CODE):
        if rel(f).startswith("kernels/"):
            continue
        for n, line in enumerate(lines(f), 1):
            if re.match(r'\s*#include\s+"\.\./kernels/', line):
                bad.append(f"{rel(f)}:{n}: {line.strip()}")
    return bad


def coupling_schedule_in_one_place():
    """The fluid-step default (kDefaultCouplingSteps x dt) and the Eq. 2.65 whole-multiple check are
    written once, in host/simulation.cpp; no experiment computes N_c or divides fluid_dt by dt."""
    bad = []
    patterns = [r"kDefaultCouplingSteps\s*\)?\s*\*", r"\b100(\.0)?\s*\*\s*c\.dt\b", r"whole multiple of time\.dt",
                r"fluid_dt\s*/\s*c\.dt"]
    for f in sources("host", "bench"):
        if rel(f) == "host/simulation.cpp":
            continue
        for n, line in enumerate(lines(f), 1):
            if any(re.search(p, code_of(line)) for p in patterns):
                bad.append(f"{rel(f)}:{n}: {line.strip()}")
    found = sum(1 for line in lines(ROOT / "host/simulation.cpp") if re.search(patterns[2], code_of(line)))
    if found != 1:
        bad.append(f"host/simulation.cpp: the Eq. 2.65 check appears {found} times (expected once)")
    return bad


def case_enums_named_only_in_case_cpp():
    """Case choices are enums parsed in host/case.cpp by one name table: nowhere else is a case
    choice compared with its name (name_of(...) == "..."), nor a kind/model field with a string."""
    bad = []
    fields = r"(kind|drag_model|preconditioner|void_fraction|restitution_model|fluid_boundary|target|bed_source)"
    patterns = [rf"\bc\w*\.{fields}\s*[!=]=\s*\"", rf"\"\s*[!=]=\s*\w+\.{fields}\b",
                r"name_of\([^()]*\)\)?\s*[!=]=", r"[!=]=\s*(std::string\()?name_of\("]
    for f in sources("host", "bench", "tests"):
        if rel(f) == "host/case.cpp":
            continue
        for n, line in enumerate(lines(f), 1):
            if any(re.search(p, line) for p in patterns):
                bad.append(f"{rel(f)}:{n}: {line.strip()}")
    return bad


# Functions allowed past MAX_FUNCTION_LINES, and why.
MAX_FUNCTION_LINES = 120
LONG_FUNCTION_EXCEPTIONS = {
}


def no_long_functions():
    """No function body in include/, kernels/, host/, bench/ or tests/ is longer than about 120 lines."""
    bad = []
    for f in sources("include", "kernels", "host", "bench", "tests"):
        text = lines(f)
        i = 0
        while i < len(text):
            if text[i] == "{":
                j = i - 1
                while j > 0 and not re.search(r"\w+\s*\(", text[j]):
                    j -= 1
                m = re.search(r"([\w:~]+)\s*\(", text[j])
                name = m.group(1) if m else "?"
                k = i + 1
                while k < len(text) and text[k] != "}":
                    k += 1
                length = k - i - 1
                if length > MAX_FUNCTION_LINES and (rel(f), name) not in LONG_FUNCTION_EXCEPTIONS:
                    bad.append(f"{rel(f)}:{j + 1}: {name} is {length} lines (limit {MAX_FUNCTION_LINES})")
                i = k
            i += 1
    return bad


CHECKS = [include_is_kernel_api_only, laws_are_included_from_the_api, coupling_schedule_in_one_place,
          case_enums_named_only_in_case_cpp, no_long_functions]


def main():
    failed = 0
    for check in CHECKS:
        if ONLY and check.__name__ != ONLY:
            continue
        problems = check()
        print(f"{check.__name__}: {'ok' if not problems else f'{len(problems)} problem(s)'}")
        for p in problems:
            print("  " + p)
        failed += bool(problems)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
