# Tests of training/ (PyTorch, Debian's /usr/bin/python3): unit tests of the training package,
# C++ / PyTorch parity of the exported model, and a short training run whose weights load in C++.
# Registered only where that interpreter imports torch and numpy (python3-torch installed).
set(SGALIGN_TRAINING_PYTHON /usr/bin/python3)
execute_process(COMMAND ${SGALIGN_TRAINING_PYTHON} -c "import torch, numpy"
                RESULT_VARIABLE SGALIGN_TORCH_MISSING OUTPUT_QUIET ERROR_QUIET)
if(SGALIGN_TORCH_MISSING)
  message(STATUS "training tests: ${SGALIGN_TRAINING_PYTHON} cannot import torch; not registered")
  return()
endif()

add_test(NAME training_units
         COMMAND ${SGALIGN_TRAINING_PYTHON} ${SGALIGN_SOURCE_ROOT}/tests/training/test_units.py
                 ${SGALIGN_SOURCE_ROOT})
set_tests_properties(training_units PROPERTIES TIMEOUT 600 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")

# The integration tests run the real pipeline through the command-line tool.
if(TARGET sgalign)
  add_test(NAME training_parity
           COMMAND ${SGALIGN_TRAINING_PYTHON} ${SGALIGN_SOURCE_ROOT}/tests/training/test_parity.py
                   $<TARGET_FILE:sgalign> ${SGALIGN_SOURCE_ROOT})
  add_test(NAME training_smoke
           COMMAND ${SGALIGN_TRAINING_PYTHON} ${SGALIGN_SOURCE_ROOT}/tests/training/test_smoke.py
                   $<TARGET_FILE:sgalign> ${SGALIGN_SOURCE_ROOT})
  set_tests_properties(training_parity training_smoke PROPERTIES TIMEOUT 600
                       ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()
