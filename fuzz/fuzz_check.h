// What the fuzz targets share: an invariant whose failure makes the input a finding.
#pragma once

#include <cstdio>
#include <cstdlib>

namespace sgalign::fuzz {

// Aborts (libFuzzer then saves the input as a crash) when `ok` is false.
inline void Check(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz invariant violated: %s\n", what);
  std::abort();
}

}  // namespace sgalign::fuzz
