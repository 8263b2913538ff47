#!/usr/bin/env bash
# Fails if a firmware image links a heap allocator (newlib's malloc family or a working
# _sbrk other than our trap). The heap policy is "no malloc in the image"; this checks it on
# the linked artefact, not on intentions.
set -euo pipefail
image="${1:?usage: check_no_allocator.sh IMAGE.elf}"
[ -f "$image" ] || { echo "check_no_allocator.sh: no image at '$image'" >&2; exit 2; }
found=$(arm-none-eabi-nm "$image" | awk '$3 ~ /^(_?malloc|_malloc_r|_calloc_r|_realloc_r|__real_malloc|_free_r|__malloc_av_|_sbrk_r)$/ { print $3 }')
if [ -n "$found" ]; then
  echo "allocator symbols linked into $(basename "$image"):" $found
  exit 1
fi
echo "no allocator linked into $(basename "$image")"
