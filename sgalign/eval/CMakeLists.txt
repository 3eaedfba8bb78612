sgalign_library(sgalign_eval
  SOURCES node_matching_metrics.cpp
  PUBLIC_DEPS sgalign_matching)
