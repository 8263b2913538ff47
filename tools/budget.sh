#!/usr/bin/env bash
# Memory budget report for a firmware image: flash and RAM by section, the largest symbols
# and the worst stack frames (from the -fstack-usage .su files of the build).
#
#   tools/budget.sh [--check BUDGETS [--measured MEASURED]] IMAGE.elf [BUILD_DIR]
#   tools/budget.sh                   report on build/cortex-m7/.../selftest.elf
#
# With --check, compares with a budgets file ("key bytes" lines: flash_bytes, ram_bytes,
# max_stack_frame_bytes, stack_bytes) and exits 1 if any is exceeded. Any other key in the
# budgets file is a measured quantity (instructions per inference, arena high-water mark...)
# looked up in MEASURED ("key value" lines, e.g. tools/qemu_icount/controller_measure.py's).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
budgets=""
measured=""
if [ "${1:-}" = "--check" ]; then budgets="${2:?--check needs a budgets file}"; shift 2; fi
if [ "${1:-}" = "--measured" ]; then measured="${2:?--measured needs a file}"; shift 2; fi
image="${1:-$here/build/cortex-m7/firmware_core/targets/mps2_an500/selftest.elf}"
build_dir="${2:-$here/build/cortex-m7}"
[ -f "$image" ] || { echo "budget.sh: no image at '$image' (build the cortex-m7 preset first)" >&2; exit 2; }
[ -z "$budgets" ] || [ -f "$budgets" ] || { echo "budget.sh: no budgets file at '$budgets'" >&2; exit 2; }
[ -z "$measured" ] || [ -f "$measured" ] || { echo "budget.sh: no measurements at '$measured'" >&2; exit 2; }
size_tool=arm-none-eabi-size
nm_tool=arm-none-eabi-nm
command -v "$size_tool" >/dev/null || { echo "budget.sh: $size_tool not installed (run tools/setup.sh)" >&2; exit 2; }

section() { "$size_tool" -A "$image" | awk -v s="$1" '$1 == s { print $2; found=1 } END { if (!found) print 0 }'; }
text=$(section .text); rodata=$(section .rodata); vectors=$(section .isr_vector)
exidx=$(section .ARM.exidx); init=$(section .init_array); data=$(section .data); bss=$(section .bss)
psram=$(section .psram)
flash=$((vectors + text + rodata + exidx + init + data))
ram=$((data + bss))
stack_size=$("$nm_tool" -t d "$image" | awk '$3 == "__stack_size" { print $1 + 0 }')
stack_size=${stack_size:-0}

echo "== firmware budget: $(basename "$image") =="
printf '%-12s %10s\n' section bytes
for s in .isr_vector .text .rodata .ARM.exidx .init_array .data .bss .psram; do
  printf '%-12s %10s\n' "$s" "$(section "$s")"
done
printf 'flash (vectors+text+rodata+exidx+init+data): %s bytes\n' "$flash"
printf 'ram   (data+bss): %s bytes, plus a %s-byte stack; psram: %s bytes\n' "$ram" "$stack_size" "$psram"

echo "-- largest symbols --"
"$nm_tool" -t d -S --size-sort -C "$image" | tail -n 10 | sort -rn -k2,2 |
  awk '{ size = $2 + 0; type = $3; $1 = $2 = $3 = ""; sub(/^ +/, ""); printf "%8d  %s  %s\n", size, type, $0 }'

echo "-- worst stack frames (-fstack-usage) --"
worst_frame=0
su_files=$(find "$build_dir" -name '*.su' 2>/dev/null)
if [ -n "$su_files" ]; then
  # .su lines: "file:line:col:function<TAB>bytes<TAB>static|dynamic|bounded"
  # shellcheck disable=SC2086
  frames=$(cat $su_files | awk -F'\t' -v root="$here/" '{ sub(root, "", $1); print $2 "\t" $3 "\t" $1 }' | sort -rn -k1,1 | uniq)
  # Here-strings, not pipes from echo: under pipefail, head/grep -q closing early would kill
  # echo with SIGPIPE and fail the check at random.
  head -n 10 <<<"$frames" | awk -F'\t' '{ printf "%8d  %-8s %.160s\n", $1, $2, $3 }'
  worst_frame=$(head -n 1 <<<"$frames" | cut -f1)
  if grep -q $'\tdynamic' <<<"$frames"; then echo "note: some frames are dynamic (alloca/VLA)"; fi
else
  echo "(no .su files under $build_dir)"
fi

[ -n "$budgets" ] || exit 0
echo "-- check against $budgets --"
over=0
check() {
  local key="$1" value="$2" limit
  limit=$(awk -v k="$key" '$1 == k { print $2 }' "$budgets")
  if [ -z "$limit" ]; then echo "budget.sh: '$budgets' has no '$key'" >&2; over=1; return; fi
  if [ "$value" -gt "$limit" ]; then
    echo "OVER BUDGET: $key = $value > $limit"; over=1
  else
    echo "ok: $key = $value <= $limit ($((100 * value / limit))%)"
  fi
}
check flash_bytes "$flash"
check ram_bytes "$ram"
check max_stack_frame_bytes "$worst_frame"
check stack_bytes "$stack_size"
# Measured budgets: every other key of the budgets file, in its order.
for key in $(awk '!/^#/ && NF >= 2 { print $1 }' "$budgets"); do
  case "$key" in flash_bytes|ram_bytes|max_stack_frame_bytes|stack_bytes) continue ;; esac
  if [ -z "$measured" ]; then echo "budget.sh: '$key' is a measured budget: pass --measured FILE" >&2; over=1; continue; fi
  value=$(awk -v k="$key" '$1 == k { print $2 }' "$measured")
  if [ -z "$value" ]; then echo "budget.sh: '$measured' has no measurement '$key'" >&2; over=1; continue; fi
  check "$key" "$value"
done
exit "$over"
