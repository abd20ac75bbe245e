#!/usr/bin/env bash
# Every function declared VELEST_RT must be noexcept. A declaration may span
# lines: we join from VELEST_RT to the first '{' or ';' and look for noexcept.
set -euo pipefail
cd "$(dirname "$0")/.."
status=0
while IFS= read -r f; do
  awk -v file="$f" '
    /VELEST_RT/ && !/#define/ && !/^[[:space:]]*\/\// { collecting=1; decl=""; line=NR }
    collecting { decl = decl " " $0; if ($0 ~ /[{;]/) { collecting=0;
        if (decl !~ /noexcept/) { printf "%s:%d: VELEST_RT function is not noexcept:%s\n", file, line, decl; bad=1 } } }
    END { exit bad }' "$f" || status=1
done < <(git ls-files -- '*.hpp' '*.cpp' '*.h' | grep -v '^platform/include/velest/platform/realtime.hpp$')
exit $status
