#!/usr/bin/python3
"""Checks that firmware-side C++ stays freestanding.

The code under firmware/, can_protocol/, hal/ (every backend except the host-only ones,
hal/linux/), pil/ (the processor-in-the-loop replay) and images/ (the Cortex-M images) must
build and run on a Cortex-M4F without an operating system: no heap, no exceptions, no RTTI,
no hosted library headers, no dynamic-size Eigen objects, no mutable global state, and no libm transcendental calls (firmware/include/firmware/fmath.hpp gives the
same bits on host and target; libm does not).

    tools/check_freestanding.py                 # scan the default folders of the repository
    tools/check_freestanding.py PATH...         # scan these files or folders instead
    tools/check_freestanding.py --list-rules

Prints `file:line: rule: message` for every hit and exits 1 if there is any, 0 if none,
2 on a usage error. Comments, string and character literals are blanked before matching,
so prose about `new` or `throw` is fine. Registered as CTest test lint.freestanding; the
test lint.freestanding_catches proves each rule fires on tests/lint/fixtures/.

Exemptions, for what bare metal cannot do otherwise (an interrupt handler has no arguments,
so it finds its object through one file-scope pointer): a comment on the reported line

    SysTickClock* volatile active_clock = nullptr;  // freestanding-allow(mutable-global): ISR hook

suppresses exactly the named rule on exactly that line (a multi-line statement is reported at
its first line). The reason after the colon is required. A marker with an unknown rule, without
a reason, or with nothing to suppress on its line is itself reported (rule allow-marker).
Markers inside string literals are not markers. Fixture: tests/lint/fixtures/allow_marker.cpp.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from dataclasses import dataclass, field

DEFAULT_DIRS = ("firmware", "can_protocol", "hal", "pil", "images")
# Backends that only ever run on a hosted OS. hal/sim is NOT here: it also builds for the target.
HOST_ONLY_DIRS = ("hal/linux",)
SOURCE_EXTENSIONS = (".h", ".hh", ".hpp", ".hxx", ".c", ".cc", ".cpp", ".cxx", ".ipp", ".inl", ".tpp")

RULES = {
    "heap-new": "`new` expression (heap); use fixed-capacity storage (placement new is fine)",
    "heap-delete": "`delete` expression (heap)",
    "heap-malloc": "C heap call (malloc/calloc/realloc/free/...)",
    "exceptions": "exceptions (throw/try/catch); firmware builds with -fno-exceptions",
    "rtti": "RTTI (dynamic_cast/typeid); firmware builds with -fno-rtti",
    "std-heap-type": "standard type that allocates (container, std::string, std::function, smart pointer)",
    "hosted-include": "hosted standard header",
    "eigen-dynamic": "dynamic-size Eigen object; use fixed sizes",
    "mutable-global": "mutable variable at namespace scope; keep state in objects the caller owns",
    "mutable-static": "mutable static/thread_local variable (function-local or static data member)",
    "libm": "libm math call; use firmware/include/firmware/fmath.hpp (fm::sin, fm::sqrt, ...)",
    "allow-marker": "freestanding-allow marker with an unknown rule, without a reason, or with "
                    "nothing to suppress on its line",
}

HOSTED_HEADERS = (
    "iostream istream ostream fstream sstream strstream iomanip streambuf syncstream "
    "thread jthread mutex shared_mutex condition_variable future stop_token semaphore latch barrier "
    "chrono random string vector functional memory memory_resource "
    "map unordered_map set unordered_set list forward_list deque queue stack "
    "regex exception stdexcept typeinfo any filesystem locale codecvt"
).split()

HEAP_STD_TYPES = (
    "vector string wstring u8string u16string u32string basic_string function "
    "map multimap unordered_map unordered_multimap set multiset unordered_set unordered_multiset "
    "list forward_list deque queue stack priority_queue "
    "shared_ptr weak_ptr unique_ptr make_shared make_unique allocate_shared any"
).split()

LIBM = (
    "sin cos tan asin acos atan atan2 sinh cosh tanh asinh acosh atanh exp exp2 expm1 "
    "log log2 log10 log1p pow sqrt cbrt hypot fmod remainder erf erfc tgamma lgamma sincos"
).split()
_LIBM_ALT = "|".join(LIBM)

TOKEN_RULES = [
    # `new T`, `new T[n]`, `new (std::nothrow) T`, `operator new`; placement `new (buf) T` is not a heap use.
    ("heap-new", re.compile(r"\boperator\s+new\b|\bnew\b(?!\s*\((?!\s*std\s*::\s*nothrow))")),
    ("heap-malloc", re.compile(
        r"(?<![\w.>:])(?:std\s*::\s*|::\s*)?"
        r"(?:malloc|calloc|realloc|reallocarray|free|aligned_alloc|posix_memalign|memalign|valloc|pvalloc|strdup|strndup)"
        r"\s*\(")),
    ("exceptions", re.compile(r"\b(?:throw|try|catch)\b")),
    ("rtti", re.compile(r"\b(?:dynamic_cast|typeid)\b")),
    ("std-heap-type", re.compile(r"\bstd\s*::\s*(?:pmr\s*::\s*)?(?:" + "|".join(HEAP_STD_TYPES) + r")\b")),
    ("hosted-include", re.compile(r"^\s*#\s*include\s*<\s*(?:" + "|".join(HOSTED_HEADERS) + r")\s*>")),
    ("eigen-dynamic", re.compile(
        r"\bEigen\s*::\s*Dynamic\b|\b(?:Matrix|Vector|RowVector|Array)(?:X|\dX)\w*\b")),
    ("libm", re.compile(
        # std::sin(...), ::sin(...), sinf(...), __builtin_sinf(...); bare sin(...) is fm's own.
        r"(?:\bstd\s*::\s*|(?<![\w:])::\s*)(?:" + _LIBM_ALT + r")[fl]?\s*\("
        r"|(?<![\w.>:])(?:" + _LIBM_ALT + r")[fl]\s*\("
        r"|\b__builtin_(?!sqrt)(?:" + _LIBM_ALT + r")[fl]?\s*\(")),
]
DELETE_RE = re.compile(r"\bdelete\b")
INCLUDE_RE = re.compile(r"^\s*#\s*include\b")
HOSTED_INCLUDE_RE = dict(TOKEN_RULES)["hosted-include"]
NOT_A_TYPE = {"return", "co_return", "else", "do", "case", "throw", "sizeof", "and", "or", "not"}


def _declares_function(text: str, pos: int) -> bool:
    """True if the call-like `name(` at pos is the name of a function being declared, as in
    `void free(int slot);` (a pool's member) or `void* malloc(std::size_t n)`, not a call."""
    before = text[:pos].rstrip()
    if before.endswith(("*", "&")):
        return True
    m = re.search(r"([A-Za-z_]\w*)$", before)
    return bool(m) and m.group(1) not in NOT_A_TYPE


@dataclass
class Hit:
    path: str
    line: int
    rule: str
    text: str


# ------------------------------------------------------------------------------------------
# Blanking comments and literals


def blank_comments_and_literals(src: str, keep_comments: bool = False) -> str:
    """Replaces comments and the contents of string/char literals by spaces, keeping every
    newline (and so every line number) and the quotes themselves. With keep_comments, only
    the literals are blanked."""
    out = []
    i, n = 0, len(src)
    while i < n:
        c = src[i]
        nxt = src[i + 1] if i + 1 < n else ""
        if c == "/" and nxt == "/":
            j = src.find("\n", i)
            j = n if j < 0 else j
            out.append(src[i:j] if keep_comments else " " * (j - i))
            i = j
        elif c == "/" and nxt == "*":
            j = src.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(src[i:j] if keep_comments else re.sub(r"[^\n]", " ", src[i:j]))
            i = j
        elif c == '"':
            # Raw string? Look back for R, u8R, LR, uR, UR directly before the quote.
            m = re.search(r"(?:\bu8|\b[uUL])?R$", src[max(0, i - 3):i])
            if m and (i - len(m.group(0)) == 0 or not (src[i - len(m.group(0)) - 1].isalnum()
                                                      or src[i - len(m.group(0)) - 1] == "_")):
                dm = re.match(r'"([^()\\\s]{0,16})\(', src[i:])
                if dm:
                    end = src.find(")" + dm.group(1) + '"', i)
                    end = n if end < 0 else end + len(dm.group(1)) + 2
                    body = src[i + 1:end - 1]
                    out.append('"' + re.sub(r"[^\n]", " ", body) + '"')
                    i = end
                    continue
            j = i + 1
            while j < n and src[j] != '"' and src[j] != "\n":
                j += 2 if src[j] == "\\" else 1
            out.append('"' + " " * (min(j, n) - i - 1) + ('"' if j < n and src[j] == '"' else ""))
            i = j + 1 if j < n and src[j] == '"' else j
        elif c == "'":
            # A digit separator (1'000'000) follows a number; a character literal does not.
            k = i
            while k > 0 and (src[k - 1].isalnum() or src[k - 1] in "_."):
                k -= 1
            if k < i and src[k].isdigit():
                out.append(c)
                i += 1
                continue
            j = i + 1
            while j < n and src[j] != "'" and src[j] != "\n":
                j += 2 if src[j] == "\\" else 1
            out.append("'" + " " * (min(j, n) - i - 1) + ("'" if j < n and src[j] == "'" else ""))
            i = j + 1 if j < n and src[j] == "'" else j
        else:
            out.append(c)
            i += 1
    return "".join(out)


def blank_preprocessor(text: str) -> str:
    """Blanks preprocessor directives (with their continuation lines) for the structural pass."""
    lines = text.split("\n")
    cont = False
    for idx, line in enumerate(lines):
        if cont or line.lstrip().startswith("#"):
            cont = line.endswith("\\")
            lines[idx] = " " * len(line)
    return "\n".join(lines)


# ------------------------------------------------------------------------------------------
# Declarations: a light structural pass over braces and statements


def _top_level(s: str):
    """Yields (index, char, depth) with depth counting (), [], {} and <> nesting."""
    depth = 0
    for idx, ch in enumerate(s):
        if ch in "([{<":
            yield idx, ch, depth
            depth += 1
        elif ch in ")]}>":
            depth = max(0, depth - 1)
            yield idx, ch, depth
        else:
            yield idx, ch, depth


def _first_top(s: str, chars: str) -> int:
    for idx, ch, depth in _top_level(s):
        if depth == 0 and ch in chars:
            return idx
    return -1


def _strip_templates(s: str) -> str:
    out, depth = [], 0
    for ch in s:
        if ch == "<":
            depth += 1
        elif ch == ">":
            depth = max(0, depth - 1)
        elif depth == 0:
            out.append(ch)
    return "".join(out)


ATTR_RE = re.compile(r"\[\[.*?\]\]|\balignas\s*\([^)]*\)|__attribute__\s*\(\(.*?\)\)")
ACCESS_ONLY_RE = re.compile(r"^(?:public|private|protected)\s*:$")
ACCESS_RE = re.compile(r"^(?:(?:public|private|protected)\s*:\s*)+")
SKIP_HEAD_RE = re.compile(
    r"^(?:using|typedef|template|static_assert|namespace|friend|concept|return|goto|case|default"
    r"|break|continue|asm|__asm__|operator)\b")
CLASS_KEY_RE = re.compile(r"\b(?:class|struct|union|enum)\b")
BLOCK_HEAD_RE = re.compile(r"^(?:do|else|try)$|:$")


def _is_immutable(decl: str) -> bool:
    """decl: declaration specifiers and declarator, initialiser removed."""
    if re.search(r"\bconstexpr\b", decl):
        return True
    d = _strip_templates(decl)
    if "*" in d:
        return bool(re.search(r"\bconst\b", d[d.rfind("*") + 1:]))
    if "&" in d:
        return True  # a reference binds once
    return bool(re.search(r"\bconst\b", d))


def _declared_variable(stmt: str, allow_parens: bool) -> str | None:
    """If stmt (a full statement, no trailing ';') declares a variable, returns the part before
    its initialiser; otherwise None. Function declarations are not variables."""
    s = ATTR_RE.sub(" ", stmt).strip()
    s = re.sub(r'^extern\s*"\s*"\s*', "", s)
    if not s or SKIP_HEAD_RE.match(s):
        return None
    cut = _first_top(s, "={")
    head = s if cut < 0 else s[:cut]
    paren = _first_top(head, "(")
    if paren >= 0:
        if re.match(r"\(\s*[*&]\s*(?:const\s+)?\w+\s*\)", head[paren:]):  # function pointer variable
            return head
        if not allow_parens:
            return None
        head = head[:paren]
    head = re.sub(r"(?:\s*\[[^\]]*\])+\s*$", "", head).strip()  # array bounds
    if CLASS_KEY_RE.match(head) and "{}" not in s:
        return None  # forward declaration or elaborated type only
    # A declaration has a type and a name: at least two words (or a *, & between them).
    if not re.search(r"[\w>*&]\s*[*&]*\s*[A-Za-z_][\w:]*$", head) or not re.search(r"\S\s+\S|[*&]", head):
        return None
    return head


@dataclass
class Frame:
    kind: str  # "ns", "class", "block", "init"
    stmt: list = field(default_factory=list)
    stmt_line: int = 0
    paren: int = 0
    continue_outer: bool = False


def _classify_brace(head: str, outer_kind: str, paren: int) -> tuple[str, bool]:
    """Kind of scope a `{` opens after `head` in a scope of `outer_kind`, and whether the
    enclosing statement continues after the matching `}`."""
    h = ATTR_RE.sub(" ", head).strip()
    h = ACCESS_RE.sub("", h)
    if paren > 0:
        return "init", True  # a lambda or braced argument inside a call
    if _first_top(h, "=") >= 0:
        return "init", True  # braced initialiser or lambda on the right of '='
    if re.match(r"^(?:inline\s+)?namespace\b", h) or re.match(r'^extern\s*"\s*"$', h):
        return "ns", False
    if _first_top(h, "(") >= 0:
        return "block", False  # function body, if/for/while/switch body
    if CLASS_KEY_RE.search(h) and outer_kind != "block" or re.match(r"^(?:class|struct|union|enum)\b", h):
        return "class", True
    if not h or BLOCK_HEAD_RE.search(h):
        return "block", False
    if outer_kind == "block":
        return ("init", True) if re.search(r"\w\s+\w|[>*&]\s*\w", h) else ("block", False)
    return "init", True  # `Type name{...}`


def structural_hits(text: str):
    """text: comments, literals and preprocessor lines blanked. Yields (line, rule)."""
    stack = [Frame("ns")]
    line = 1
    for ch in text:
        top = stack[-1]
        if ch == "\n":
            line += 1
            if top.stmt:
                top.stmt.append(" ")
            continue
        if not top.stmt and not ch.isspace():
            top.stmt_line = line
        if ch in "([":
            top.paren += 1
            top.stmt.append(ch)
        elif ch in ")]":
            top.paren = max(0, top.paren - 1)
            top.stmt.append(ch)
        elif ch == "{":
            head = "".join(top.stmt)
            kind, cont = _classify_brace(head, top.kind, top.paren)
            if not cont:
                top.stmt = []
            stack.append(Frame(kind, continue_outer=cont))
        elif ch == "}":
            if len(stack) == 1:
                continue  # unbalanced; ignore
            done = stack.pop()
            outer = stack[-1]
            if done.continue_outer:
                outer.stmt.append("{}")
        elif ch == ";" and top.paren == 0:
            stmt = "".join(top.stmt).strip()
            top.stmt = []
            rule = _statement_rule(stmt, top.kind)
            if rule:
                yield top.stmt_line, rule
        elif top.stmt or not ch.isspace():
            top.stmt.append(ch)
            if ch == ":" and top.kind == "class" and ACCESS_ONLY_RE.match("".join(top.stmt)):
                top.stmt = []  # `public:` belongs to no statement


def _statement_rule(stmt: str, kind: str) -> str | None:
    if not stmt:
        return None
    s = ACCESS_RE.sub("", ATTR_RE.sub(" ", stmt).strip())
    is_static = re.match(r"^(?:(?:inline|extern|volatile|mutable)\s+)*(?:static|thread_local)\b", s)
    if kind == "ns":
        s = re.sub(r'^extern\s*"\s*"\s*', "", s)
        if "{}" in s and CLASS_KEY_RE.match(s):
            # struct X {...} var;  -- a variable only if a name follows the body
            tail = s[s.rfind("{}") + 2:].strip()
            if re.match(r"^[*&\s]*[A-Za-z_]\w*", tail) and not re.match(r"^\s*const\b", s):
                return "mutable-global"
            return None
        decl = _declared_variable(s, allow_parens=False)
        if decl is not None and not _is_immutable(decl):
            return "mutable-global"
        return None
    if is_static:
        decl = _declared_variable(s, allow_parens=(kind == "block"))
        if decl is not None and not _is_immutable(decl):
            return "mutable-static"
    return None


# ------------------------------------------------------------------------------------------


# freestanding-allow(RULE): REASON -- the reason runs to the end of the comment or a next `//`.
ALLOW_RE = re.compile(r"freestanding-allow\(\s*([^)]*?)\s*\)(:?)[ \t]*(.*?)\s*(?://.*|\*/.*)?$")


def allow_markers(src: str) -> dict[int, list[tuple[str, str]]]:
    """{line: [(rule, reason), ...]} of the freestanding-allow markers in comments."""
    markers: dict[int, list[tuple[str, str]]] = {}
    for no, text in enumerate(blank_comments_and_literals(src, keep_comments=True).split("\n"), 1):
        start = 0
        while True:
            at = text.find("freestanding-allow(", start)
            if at < 0:
                break
            m = ALLOW_RE.match(text, at)
            rule, colon, reason = m.groups() if m else ("", "", "")
            if not colon:
                reason = ""  # `freestanding-allow(rule) text`: not the marker's form
            markers.setdefault(no, []).append((rule, reason if re.search(r"[A-Za-z]", reason) else ""))
            start = at + 1
    return markers


def check_text(path: str, src: str) -> list[Hit]:
    clean = blank_comments_and_literals(src)
    lines = clean.split("\n")
    raw_lines = src.split("\n")
    found: dict[tuple[int, str], None] = {}
    for no, text in enumerate(lines, start=1):
        if INCLUDE_RE.match(text):  # `#include <new>` is no `new`; only the header rule applies
            if HOSTED_INCLUDE_RE.match(text):
                found[(no, "hosted-include")] = None
            continue
        for rule, rx in TOKEN_RULES:
            if rule == "heap-malloc":
                if any(not _declares_function(text, m.start()) for m in rx.finditer(text)):
                    found[(no, rule)] = None
            elif rx.search(text):
                found[(no, rule)] = None
        for m in DELETE_RE.finditer(text):
            before = text[:m.start()].rstrip()
            if not before.endswith("="):  # `= delete` deletes a function, not memory
                found[(no, "heap-delete")] = None
                break
    for no, rule in structural_hits(blank_preprocessor(clean)):
        found[(no, rule)] = None
    for no, marks in allow_markers(src).items():
        for rule, reason in marks:
            if rule in RULES and rule != "allow-marker" and reason and (no, rule) in found:
                del found[(no, rule)]
            else:
                found[(no, "allow-marker")] = None
    hits = []
    for no, rule in sorted(found, key=lambda k: (k[0], k[1])):
        text = raw_lines[no - 1].strip() if no - 1 < len(raw_lines) else ""
        hits.append(Hit(path, no, rule, text))
    return hits


def iter_sources(paths, root, excludes):
    ex = [os.path.normpath(os.path.join(root, e)) for e in excludes]

    def excluded(p):
        ap = os.path.normpath(os.path.abspath(p))
        return any(ap == e or ap.startswith(e + os.sep) for e in ex)

    for p in paths:
        if os.path.isfile(p):
            if not excluded(p):
                yield p
            continue
        for dirpath, dirnames, filenames in os.walk(p):
            dirnames[:] = sorted(d for d in dirnames if not excluded(os.path.join(dirpath, d)))
            for f in sorted(filenames):
                fp = os.path.join(dirpath, f)
                if f.endswith(SOURCE_EXTENSIONS) and not excluded(fp):
                    yield fp


def main(argv=None) -> int:
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("paths", nargs="*", help="files or folders (default: %s)" % " ".join(DEFAULT_DIRS))
    ap.add_argument("--root", default=os.path.dirname(here), help="repository root (default: %(default)s)")
    ap.add_argument("--exclude", action="append", default=None,
                    help="folder relative to --root to skip (default: %s)" % " ".join(HOST_ONLY_DIRS))
    ap.add_argument("--no-exclude", action="store_true", help="scan the host-only folders too")
    ap.add_argument("--list-rules", action="store_true", help="print the rule names and exit")
    args = ap.parse_args(argv)

    if args.list_rules:
        for name, what in RULES.items():
            print(f"{name}: {what}")
        return 0

    root = os.path.abspath(args.root)
    excludes = [] if args.no_exclude else HOST_ONLY_DIRS if args.exclude is None else args.exclude
    if args.paths:
        paths = [os.path.abspath(p) for p in args.paths]
        missing = [p for p in paths if not os.path.exists(p)]
        if missing:
            print("check_freestanding: no such file or folder: " + ", ".join(missing), file=sys.stderr)
            return 2
    else:
        paths = [os.path.join(root, d) for d in DEFAULT_DIRS if os.path.isdir(os.path.join(root, d))]
        if not paths:
            print(f"check_freestanding: none of {', '.join(DEFAULT_DIRS)} under {root}", file=sys.stderr)
            return 2

    hits, files = [], 0
    for fp in iter_sources(paths, root, excludes):
        files += 1
        with open(fp, encoding="utf-8", errors="replace") as f:
            src = f.read()
        rel = os.path.relpath(fp, root) if fp.startswith(root + os.sep) else fp
        hits.extend(check_text(rel, src))

    for h in hits:
        print(f"{h.path}:{h.line}: {h.rule}: {RULES[h.rule]}\n    {h.text}")
    if hits:
        print(f"check_freestanding: {len(hits)} forbidden construct(s) in {files} file(s)", file=sys.stderr)
        return 1
    print(f"check_freestanding: {files} file(s) clean")
    return 0


if __name__ == "__main__":
    sys.exit(main())
