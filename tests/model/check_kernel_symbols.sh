#!/usr/bin/env bash
# Checks that the object files of the kernel variants (encoder_kernels_<variant>.cpp.o: baseline,
# avx2, avx512 and the BF16 encoder avx512bf16) define no global or weak symbol outside their own
# namespaces (sgalign_eigen_<variant>, the renamed Eigen, and sgalign::model::kernels::<variant>).
# A symbol outside them could be merged by the linker with a copy compiled for another
# instruction set (sgalign/model/encoder_kernels.h).
# Arguments: the library's object files (a CMake list, ';'-separated, or separate arguments).
set -euo pipefail

objects=()
for arg in "$@"; do
  IFS=';' read -r -a parts <<<"$arg"
  objects+=("${parts[@]}")
done

found=0
status=0
for object in "${objects[@]}"; do
  name=$(basename "$object")
  if [[ ! $name =~ ^encoder_kernels_(baseline|avx2|avx512|avx512bf16)\.cpp\.o$ ]]; then continue; fi
  variant=${BASH_REMATCH[1]}
  found=$((found + 1))
  # Defined symbols that the linker sees across object files: global (upper case) and unique
  # global (u); DW.ref.__gxx_personality_v0 is the exception-handling personality reference,
  # identical in every object file.
  foreign=$(nm -C --defined-only "$object" |
    awk '$2 ~ /^[A-Zu]$/ { $1 = ""; $2 = ""; sub(/^  /, ""); print }' |
    grep -v -e "sgalign_eigen_${variant}" -e "sgalign::model::kernels::${variant}::" \
      -e '^DW\.ref\.__gxx_personality_v0$' || true)
  if [[ -n $foreign ]]; then
    echo "$name ($variant) defines symbols outside its own namespaces:"
    echo "$foreign" | head -20
    status=1
  else
    echo "$name ($variant): every exported symbol is private to the variant"
  fi
done
if [[ $found -ne 4 ]]; then
  echo "expected the 4 kernel variant object files, found $found"
  exit 1
fi
exit $status
