#!/usr/bin/env bash
# Every public firmware_core function must have a bad-argument case: fails when a function
# that libfirmware_core.a defines (strong text symbols in namespace sf, outside anonymous and
# detail namespaces) is named, in double quotes, in no case source: the tables kCases /
# kCannotFail of tests/firmware_core/entry_points/*.cpp, one source per module.
#
#   tools/check_entry_point_cases.sh NM LIBRARY CASES [NAMESPACE...]
#
# CASES is the folder of case sources (every *.cpp and *.h in it) or one source file.
# Every object of the library is checked: there is no list of exempt sources or functions.
# NAMESPACE... (core, features, nn, quant, rl) restricts the check to those parts of sf; without it
# every sf function is checked. Inline and template functions are weak or absent in nm, so
# the test lists those by hand.
#
# Test of the check itself: removing any row from kCases makes it fail, naming the function.
set -euo pipefail
nm_tool="${1:?usage: check_entry_point_cases.sh NM LIBRARY CASES [NAMESPACE...]}"
library="${2:?no library}"
cases="${3:?no case folder or source}"
shift 3
[ -f "$library" ] || { echo "check_entry_point_cases.sh: no library at '$library'" >&2; exit 2; }
if [ -d "$cases" ]; then
  mapfile -t sources < <(find "$cases" -maxdepth 1 -type f \( -name '*.cpp' -o -name '*.h' \) | sort)
elif [ -f "$cases" ]; then
  sources=("$cases")
else
  echo "check_entry_point_cases.sh: no case folder or source at '$cases'" >&2; exit 2
fi
[ "${#sources[@]}" -gt 0 ] || { echo "check_entry_point_cases.sh: no *.cpp or *.h in '$cases'" >&2; exit 2; }

# "T" only: out-of-line copies of inline functions and template instantiations are weak ("W").
# Demangled "R ns::Class::fn<T>(args) const" -> "ns::Class::fn".
functions=$("$nm_tool" -C --defined-only "$library" 2>/dev/null |
  awk '$2 == "T" { $1 = ""; $2 = ""; sub(/^ +/, ""); print }' |
  sed -E ':a; s/<[^<>]*>//g; ta' | sed -E 's/\(.*//; s/.* //' |
  grep -E '^sf::[A-Za-z_]' | grep -v -e '::detail::' -e '::$' | sort -u)
[ -n "$functions" ] || { echo "check_entry_point_cases.sh: no sf:: functions found in '$library'" >&2; exit 2; }

if [ $# -gt 0 ]; then
  pattern=""
  for ns in "$@"; do
    case "$ns" in
      core) re='^sf::[A-Za-z_0-9]+(::[A-Za-z_0-9~]+)?$' ;;  # sf::fn, sf::Class::fn
      *) re="^sf::$ns::" ;;
    esac
    pattern="${pattern:+$pattern|}$re"
  done
  functions=$(grep -E "$pattern" <<<"$functions" || true)
  # A sub-namespace function is not core even when it has the core shape.
  if [[ " $* " == *" core "* ]]; then
    others=$(printf '%s\n' features nn rl quant | grep -v -x -F -f <(printf '%s\n' "$@") | paste -sd'|' -)
    [ -z "$others" ] || functions=$(grep -v -E "^sf::($others)::" <<<"$functions" || true)
  fi
fi

missing=0
checked=0
while IFS= read -r fn; do
  [ -n "$fn" ] || continue
  checked=$((checked + 1))
  if ! grep -q -F "\"$fn\"" "${sources[@]}"; then
    echo "NO CASE: $fn is defined in $(basename "$library") but named in no kCases or kCannotFail of $cases"
    missing=$((missing + 1))
  fi
done <<<"$functions"
echo "check_entry_point_cases.sh: $checked functions checked, $missing without a case"
[ "$missing" -eq 0 ]
