#!/usr/bin/env bash
# Link check of the firmware core for the Cortex-M7 target (see docs/cortex-m7.md).
#
# Rejects any object (in a static library, an object file or a linked image) that defines or
# references heap allocation, C++ exceptions, soft-float helpers or libm, or that contains FPU
# instructions. With -mfloat-abi=soft, any float/double arithmetic in the core turns into an
# __aeabi_f*/__aeabi_d* call, so the symbol scan is what catches floating point; the disassembly
# scan catches FPU code from inline asm or per-function target attributes.
# With --image, also prints the flash and RAM bytes of that linked image, and with
# --flash-limit / --ram-limit (bytes) fails when the image exceeds them (e.g. the STM32H743's
# 2 MiB flash and the 512 KiB AXI SRAM that holds .data + .bss).
#
# Usage: link_check.sh [--nm NM] [--objdump OBJDUMP] [--size SIZE] [--image ELF]
#                      [--flash-limit BYTES] [--ram-limit BYTES] [--inputs-file LIST] [FILE...]
#   LIST holds one path per line (blank lines ignored); FILE are .a, .o or .elf files.
# Exit status: 0 clean, 1 violations found, 2 bad usage or a missing/unreadable input.
set -u -o pipefail

nm_tool=arm-none-eabi-nm
objdump_tool=arm-none-eabi-objdump
size_tool=arm-none-eabi-size
image=""
flash_limit=""
ram_limit=""
inputs=()

usage_error() {
  echo "link_check: $*" >&2
  exit 2
}

while [[ $# -gt 0 ]]; do
  case "$1" in
    --nm) nm_tool="${2:?--nm needs a program}"; shift 2 ;;
    --objdump) objdump_tool="${2:?--objdump needs a program}"; shift 2 ;;
    --size) size_tool="${2:?--size needs a program}"; shift 2 ;;
    --image) image="${2:?--image needs an ELF file}"; shift 2 ;;
    --flash-limit) flash_limit="${2:?--flash-limit needs a byte count}"; shift 2 ;;
    --ram-limit) ram_limit="${2:?--ram-limit needs a byte count}"; shift 2 ;;
    --inputs-file)
      list="${2:?--inputs-file needs a file}"
      [[ -r "$list" ]] || usage_error "inputs file '$list' is not readable"
      while IFS= read -r line || [[ -n "$line" ]]; do
        [[ -n "${line//[[:space:]]/}" ]] && inputs+=("$line")
      done <"$list"
      shift 2 ;;
    -h|--help) sed -n '2,19p' "$0"; exit 0 ;;
    -*) usage_error "unknown option '$1'" ;;
    *) inputs+=("$1"); shift ;;
  esac
done

for tool in "$nm_tool" "$objdump_tool" "$size_tool"; do
  command -v "$tool" >/dev/null || usage_error "tool '$tool' not found"
done
scanned=("${inputs[@]+"${inputs[@]}"}")
[[ -n "$image" ]] && scanned+=("$image")
[[ ${#scanned[@]} -gt 0 ]] || usage_error "nothing to check: give libraries, objects or --image"
for file in "${scanned[@]}"; do
  [[ -r "$file" ]] || usage_error "input '$file' does not exist or is not readable (not built?)"
done

# Symbol names the core must neither define nor reference (extended regular expressions).
forbidden_symbols='^('\
'malloc|calloc|realloc|free|aligned_alloc|memalign|posix_memalign|sbrk|_sbrk|_sbrk_r|'\
'_malloc_r|_calloc_r|_realloc_r|_free_r|'\
'_Zn[wa][jm].*|_Zd[la]Pv.*|'\
'__cxa_throw|__cxa_rethrow|__cxa_allocate_exception|__cxa_free_exception|'\
'__cxa_begin_catch|__cxa_end_catch|__gxx_personality_v0|_Unwind_Resume|'\
'__aeabi_[fd].*|__aeabi_(u?i2[fd]|u?l2[fd]|h2f|h2f_alt|f2h_alt)|'\
'__(add|sub|mul|div|neg)[sdxt]f3|__(eq|ne|lt|le|gt|ge|unord|cmp)[sdxt]f2|'\
'__float(un)?[sdt]i[sdxt]f|__fix(uns)?[sdxt]f[sdt]i|__extend[hsdx]f[sdxt]f2|'\
'__trunc[sdxt]f[hsdx]f2|__powi[sdx]f2|__(mul|div)[sdx]c3|'\
'(sqrt|cbrt|sin|cos|tan|asin|acos|atan|atan2|sinh|cosh|tanh|exp|exp2|expm1|log|log2|log10|'\
'log1p|pow|floor|ceil|round|lround|trunc|fabs|fmod|hypot|modf|frexp|ldexp|fma|fmin|fmax)[fl]?'\
')$'

violations=0

# 1. Symbols. `nm -A` prefixes each line with file:member: (archives) or file: (objects).
symbol_report=$(
  for file in "${scanned[@]}"; do
    "$nm_tool" -A "$file" 2>/dev/null || echo "NM_FAILED $file"
  done | awk -v pattern="$forbidden_symbols" '
    $1 == "NM_FAILED" { print "  cannot read symbols of " $2; next }
    NF >= 2 {
      symbol = $NF; type = $(NF - 1); origin = $1
      sub(/:[0-9a-fA-F]*$/, "", origin)  # drop the address field nm -A glues on
      if (symbol ~ pattern) {
        how = (type == "U") ? "references" : "defines"
        print "  " origin " " how " " symbol
      }
    }' | sort -u
)
if [[ -n "$symbol_report" ]]; then
  echo "link_check: forbidden symbols (heap, exceptions, floating point or libm):"
  echo "$symbol_report"
  violations=1
fi

# 2. FPU instructions. The M7 has no Advanced SIMD or MVE, so every v* mnemonic is FPU code.
fpu_report=$(
  for file in "${scanned[@]}"; do
    { "$objdump_tool" -d --no-show-raw-insn "$file" 2>/dev/null || echo "OBJDUMP_FAILED"; } |
      awk -v file="$file" '
        $1 == "OBJDUMP_FAILED" { print "  cannot disassemble " file; next }
        /^In archive / { in_archive = 1; next }
        / file format / { object = $1; sub(/:$/, "", object); next }
        /^[0-9a-fA-F]+ <.*>:$/ { function_name = $2; sub(/:$/, "", function_name); next }
        /^ *[0-9a-fA-F]+:\t/ {
          n = split($0, column, "\t")
          if (n >= 2 && column[2] ~ /^v[a-z]/) {
            key = (in_archive ? file ":" object : file) " in " function_name
            if (!(key in count)) first[key] = column[2] " " column[3]
            count[key]++
          }
        }
        END { for (k in count) printf "  %s: %d FPU instruction(s), first: %s\n", k, count[k], first[k] }'
  done | sort
)
if [[ -n "$fpu_report" ]]; then
  echo "link_check: FPU instructions:"
  echo "$fpu_report"
  violations=1
fi

echo "link_check: scanned ${#scanned[@]} file(s): ${scanned[*]}"

# 3. Size of the linked image: flash holds code, read-only data, tables and the .data image;
#    RAM holds .data and .bss (the stack reserve is a linker symbol, not counted here).
if [[ -n "$image" ]]; then
  for limit in "$flash_limit" "$ram_limit"; do
    [[ -z "$limit" || "$limit" =~ ^[0-9]+$ ]] || usage_error "limit '$limit' is not a byte count"
  done
  sizes=$("$size_tool" -A "$image" | awk '
    $1 ~ /^\.(vectors|text|rodata|ARM\.extab|ARM\.exidx|init_array|preinit_array|fini_array)$/ { code += $2 }
    $1 == ".data" { data = $2 }
    $1 == ".bss" { bss = $2 }
    END { printf "%d %d %d\n", code, data + 0, bss + 0 }') || usage_error "cannot read the sizes of '$image'"
  read -r code data bss <<<"$sizes"
  flash=$((code + data))
  ram=$((data + bss))
  echo "link_check: $image flash $flash bytes (text+rodata+tables $code, .data image $data)"
  echo "link_check: $image RAM $ram bytes (.data $data, .bss $bss)"
  if [[ -n "$flash_limit" ]]; then
    if ((flash > flash_limit)); then
      echo "link_check: $image flash $flash bytes exceeds the limit of $flash_limit bytes"
      violations=$((violations + 1))
    else
      echo "link_check: $image flash fits: $flash of $flash_limit bytes ($((100 * flash / flash_limit)) %)"
    fi
  fi
  if [[ -n "$ram_limit" ]]; then
    if ((ram > ram_limit)); then
      echo "link_check: $image RAM $ram bytes exceeds the limit of $ram_limit bytes"
      violations=$((violations + 1))
    else
      echo "link_check: $image RAM fits: $ram of $ram_limit bytes ($((100 * ram / ram_limit)) %)"
    fi
  fi
fi

if [[ $violations -ne 0 ]]; then
  echo "link_check: FAILED"
  exit 1
fi
echo "link_check: OK (no heap, no exceptions, no floating point)"
exit 0
