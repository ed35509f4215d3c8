#!/usr/bin/env bash
# lint.clang_format: every C++ file of the project is formatted as .clang-format says.
#
#   bash tests/lint/check_clang_format.sh [REPO_ROOT]        # check (what CTest runs)
#   bash tests/lint/check_clang_format.sh --fix [REPO_ROOT]  # reformat in place
#
# Files: in a git checkout, those git knows (tracked, plus new ones not ignored) under
# firmware/ hal/ can_protocol/ sim_host/ tools/ tests/ bench/; otherwise found on disk.
# tests/lint/fixtures/ is deliberately bad code and is skipped.
set -euo pipefail

fix=0
if [ "${1:-}" = "--fix" ]; then
  fix=1
  shift
fi
root=${1:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}
cd "$root"

CLANG_FORMAT=${CLANG_FORMAT:-clang-format}
command -v "$CLANG_FORMAT" >/dev/null 2>&1 || {
  echo "check_clang_format: $CLANG_FORMAT not found (bash tools/setup.sh installs it)" >&2
  exit 1
}

dirs=(firmware hal can_protocol sim_host tools tests bench)
pattern='\.(h|hh|hpp|hxx|c|cc|cpp|cxx|ipp|inl|tpp)$'

if git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  mapfile -t files < <(git ls-files --cached --others --exclude-standard -- "${dirs[@]}" |
    grep -E "$pattern" | grep -v '^tests/lint/fixtures/' | sort -u)
else
  existing=()
  for d in "${dirs[@]}"; do [ -d "$d" ] && existing+=("$d"); done
  files=()
  if [ "${#existing[@]}" -gt 0 ]; then
    mapfile -t files < <(find "${existing[@]}" -type f | grep -E "$pattern" |
      grep -v '^tests/lint/fixtures/' | sort)
  fi
fi

# git lists tracked files that were deleted in the work tree: keep what exists.
present=()
for f in "${files[@]}"; do [ -f "$f" ] && present+=("$f"); done
if [ "${#present[@]}" -eq 0 ]; then
  echo "check_clang_format: no C++ files found under ${dirs[*]}" >&2
  exit 1
fi

if [ "$fix" -eq 1 ]; then
  "$CLANG_FORMAT" -i "${present[@]}"
  echo "check_clang_format: formatted ${#present[@]} file(s)"
  exit 0
fi

if report=$("$CLANG_FORMAT" --dry-run -Werror "${present[@]}" 2>&1); then
  echo "check_clang_format: ${#present[@]} file(s) formatted"
  exit 0
fi
# The first violations in full, then every file that needs formatting.
printf '%s\n' "$report" | head -n 40
echo "..."
echo "check_clang_format: these files need formatting (clang-format -i FILE, or this script with --fix):"
printf '%s\n' "$report" | sed -nE 's/^([^: ]+):[0-9]+:[0-9]+: (error|warning):.*/\1/p' | sort -u | sed 's/^/  /'
exit 1
