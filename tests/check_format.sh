#!/usr/bin/env bash
# Fails listing every C++ file that clang-format would change.
set -u
fmt="$1"
cd "$2"
bad=0
while IFS= read -r f; do
  if ! "$fmt" --dry-run -Werror "$f" >/dev/null 2>&1; then
    echo "not formatted: $f"
    bad=1
  fi
done < <(git ls-files '*.h' '*.cc' 2>/dev/null || find common services tests -name '*.h' -o -name '*.cc')
exit $bad
