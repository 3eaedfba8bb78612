# What the tests and the benchmarks share: constructed scenes with known answers
# (synthetic_scenes.h). Not a library layer: only tests/ and benchmarks/ link it. The Python
# helpers beside it (headless Chromium, PNG reading, a server process) are used in place.
sgalign_library(sgalign_test_support
  SOURCES synthetic_scenes.cpp rescan_scenes.cpp
  PUBLIC_DEPS sgalign_geometry_base sgalign_core)
