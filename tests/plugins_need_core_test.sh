#!/usr/bin/env bash
# Every plugin library in the given folders links libfdi-core, what plugins build against, and
# not libfdi, the host: a plugin must load into any host of the same core.
#   plugins_need_core_test.sh PLUGIN_DIR...
set -euo pipefail
count=0
for dir in "$@"; do
  for lib in "$dir"/libfdi_*.so; do
    [ -e "$lib" ] || continue
    needed=$(readelf -d "$lib" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p')
    case " $(echo $needed) " in
      *" libfdi.so"*) echo "$lib needs the host library libfdi: $needed" >&2; exit 1 ;;
    esac
    # no_symbol is no fdi plugin at all (it links nothing of fdi); every other one needs core.
    if [ "$(basename "$lib")" != libfdi_no_symbol.so ]; then
      grep -q '^libfdi-core\.so' <<< "$needed" || {
        echo "$lib does not need libfdi-core: $needed" >&2
        exit 1
      }
    fi
    count=$((count + 1))
  done
done
[ "$count" -gt 0 ] || { echo "no plugin library in $*" >&2; exit 1; }
echo "$count plugin libraries need libfdi-core and not libfdi"
