#!/usr/bin/python3
"""mcu.no_heap_elf: proves on the linked image that nothing can allocate.

Fails if the ELF's symbol table holds any heap or exception-allocation function (malloc,
free, calloc, realloc, their newlib _r variants, sbrk, operator new/delete in every form,
__cxa_allocate_exception, __cxa_throw, ...) and reports, from the linker map (-Wl,-Map with
--cref), what pulled each one in: the file that defines it, the files that refer to it, and
for archive members the chain of references that made the linker include them.

    check_elf_no_heap.py --nm arm-none-eabi-nm --elf IMAGE.elf --map IMAGE.map
    check_elf_no_heap.py ... --expect-heap    # self-test: the canary image must be caught

Exit status: 0 clean (or, with --expect-heap, caught), 1 heap found (or not caught), 2 usage.
"""

import argparse
import re
import subprocess
import sys

# Exact (demangled) names; operator new/delete match by prefix below.
FORBIDDEN = {
    "malloc", "free", "calloc", "realloc", "reallocf", "reallocarray", "memalign",
    "aligned_alloc", "posix_memalign", "valloc", "pvalloc", "mallinfo", "malloc_usable_size",
    "_malloc_r", "_free_r", "_calloc_r", "_realloc_r", "_memalign_r", "_mallinfo_r",
    "_malloc_usable_size_r", "nano_malloc", "nano_free",
    "sbrk", "_sbrk", "_sbrk_r",
    "__cxa_allocate_exception", "__cxa_free_exception", "__cxa_allocate_dependent_exception",
    "__cxa_throw", "__cxa_rethrow",
}
PREFIXES = ("operator new", "operator delete")


def forbidden(name: str) -> bool:
    base = name.split("(", 1)[0].strip()
    return base in FORBIDDEN or name.startswith(PREFIXES)


def read_symbols(nm: str, elf: str):
    out = subprocess.run([nm, "-C", elf], capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"check_elf_no_heap: {nm} failed on {elf}:\n{out.stderr}")
    symbols = []
    for line in out.stdout.splitlines():
        m = re.match(r"^(?:[0-9a-fA-F]+)?\s+([A-Za-z])\s+(.+)$", line)
        if m:
            symbols.append((m.group(1), m.group(2)))
    return symbols


def read_map(path: str):
    """(included, cref): included[member] = (referrer, symbol); cref[symbol] = [definer, refs...]"""
    with open(path, encoding="utf-8", errors="replace") as f:
        lines = f.read().splitlines()
    included, cref = {}, {}
    section = None
    member = None
    current = None
    for line in lines:
        if line.startswith("Archive member included to satisfy reference by file (symbol)"):
            section = "archive"
            continue
        if line.startswith("Cross Reference Table"):
            section = "cref"
            continue
        if section == "archive":
            if line and not line[0].isspace():
                if re.match(r"^(Discarded input sections|Allocating common symbols|Memory Configuration)", line):
                    section = None
                    continue
                member = line.strip()
            elif line.strip() and member:
                m = re.match(r"^\s+(.+?) \((.+)\)$", line)
                if m:
                    included[member] = (m.group(1), m.group(2))
                member = None
        elif section == "cref":
            if not line.strip() or line.startswith("Symbol "):
                continue
            if not line[0].isspace():
                parts = re.split(r"\s{2,}", line.strip(), maxsplit=1)
                current = parts[0]
                cref[current] = [parts[1]] if len(parts) > 1 else []
            elif current is not None:
                cref[current].append(line.strip())
    return included, cref


def short(path: str) -> str:
    # /usr/lib/gcc/arm-none-eabi/12.2.1/../../../arm-none-eabi/lib/thumb/.../libc_nano.a(x.o)
    m = re.search(r"([^/]+\.a\([^)]*\))$", path)
    return m.group(1) if m else path


def root(file: str, included):
    """The object file (not an archive member) at the top of file's inclusion chain, and the
    symbol it asked for."""
    seen, symbol = set(), None
    while file in included and file not in seen:
        seen.add(file)
        file, symbol = included[file]
    return file, symbol


def chain(file: str, included, depth=0, seen=None) -> list:
    """Why the linker took `file` in: its reference chain up to an object file."""
    seen = seen or set()
    lines = []
    while file in included and file not in seen and depth < 20:
        seen.add(file)
        referrer, symbol = included[file]
        lines.append(f"{'  ' * (depth + 2)}{short(file)} was included for {symbol!r}, "
                     f"referenced by {short(referrer)}")
        file = referrer
        depth += 1
    return lines


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--nm", required=True)
    ap.add_argument("--elf", required=True)
    ap.add_argument("--map", required=True)
    ap.add_argument("--expect-heap", action="store_true",
                    help="self-test: succeed only if a heap function IS found and explained")
    args = ap.parse_args()

    symbols = read_symbols(args.nm, args.elf)
    if not symbols:
        print(f"check_elf_no_heap: no symbols in {args.elf} (stripped?): cannot prove anything")
        return 1
    hits = sorted({name for kind, name in symbols if forbidden(name)})
    included, cref = read_map(args.map)
    if not cref:
        print(f"check_elf_no_heap: no cross reference table in {args.map} (link with -Wl,--cref)")
        return 1

    explained = 0
    roots = {}
    for name in hits:
        print(f"FORBIDDEN {name}")
        files = cref.get(name)
        if files is None:
            files = next((v for k, v in cref.items() if k.split("(", 1)[0] == name.split("(", 1)[0]),
                         None)
        if not files:
            print("    (not in the map's cross reference table)")
            continue
        explained += 1
        for f in files:
            top, symbol = root(f, included)
            if top not in included and not re.search(r"\.a\(", top):
                roots.setdefault(short(top), set()).add(symbol or name)
        print(f"    defined in {short(files[0])}")
        for line in chain(files[0], included):
            print(line)
        for ref in files[1:]:
            print(f"    referenced by {short(ref)}")
            for line in chain(ref, included, 1):
                print(line)

    for top, wanted in sorted(roots.items()):
        print(f"PULLED IN BY {top}: {', '.join(sorted(wanted))}")
    if not hits:
        members = sorted({short(m) for m in included if re.search(r"\.a\(", m)})
        print("library members linked: " + (", ".join(members) if members else "none"))
    print(f"check_elf_no_heap: {len(symbols)} symbols in {args.elf}, "
          f"{len(hits)} heap or exception-allocation function(s)")
    if args.expect_heap:
        if hits and explained == len(hits):
            print("check_elf_no_heap: the canary's allocators were caught and explained")
            return 0
        print("check_elf_no_heap: FAILED to catch the canary's allocators")
        return 1
    if hits:
        print("check_elf_no_heap: FAILED: the image can allocate (see what pulled it in above)")
        return 1
    print("check_elf_no_heap: no heap: none of malloc, free, calloc, realloc, sbrk, operator "
          "new/delete, __cxa_allocate_exception, __cxa_throw is linked")
    return 0


if __name__ == "__main__":
    sys.exit(main())
