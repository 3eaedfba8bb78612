sgalign_test(core_test
  SOURCES status_test.cpp predicates_test.cpp validation_test.cpp
  DEPS sgalign_core)
