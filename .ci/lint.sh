#!/usr/bin/env bash
# Format and lint checks for velest's own sources.
#   .ci/lint.sh <build-dir-with-compile_commands.json>
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}

mapfile -t sources < <(git ls-files -- '*.cpp' '*.hpp' '*.h' '*.cc' | grep -v '^test/data/')
echo "lint: clang-format on ${#sources[@]} files"
clang-format --dry-run -Werror "${sources[@]}"

echo "lint: real-time marker check"
bash .ci/check-realtime.sh

# Only the units this build compiles: a file for another target (nn/src/kernel_neon.cpp) has no compile
# command here, and the cross presets build it with -Werror.
units=()
skipped=()
while read -r f; do
  if grep -qF "\"file\": \"$PWD/$f\"" "$build/compile_commands.json"; then units+=("$f"); else skipped+=("$f"); fi
done < <(git ls-files -- '*.cpp' | grep -E '^(app|drivers|estimation|nn|platform|tools)/')
echo "lint: clang-tidy on ${#units[@]} translation units${skipped[0]:+ (not compiled by this build: ${skipped[*]})}"
if [ ${#units[@]} -gt 0 ]; then
  log=$(mktemp)
  if ! printf '%s\n' "${units[@]}" | xargs -P 2 -n 4 clang-tidy -p "$build" --quiet --extra-arg=-Wno-unknown-warning-option >"$log" 2>&1; then
    grep -v -E '^[0-9]+ warnings? generated|^Suppressed|^Use -header-filter' "$log"
    echo "lint: clang-tidy failed" >&2
    exit 1
  fi
fi
echo "lint: ok"
