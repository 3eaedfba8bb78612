# Tests of training/ (PyTorch, Debian's /usr/bin/python3): unit tests of the training package,
# C++ / PyTorch parity of the exported model, and a short training run whose weights load in C++.
set(SGALIGN_TRAINING_PYTHON /usr/bin/python3)

add_test(NAME training_units
         COMMAND ${SGALIGN_TRAINING_PYTHON} ${SGALIGN_SOURCE_ROOT}/tests/training/test_units.py
                 ${SGALIGN_SOURCE_ROOT})
add_test(NAME training_parity
         COMMAND ${SGALIGN_TRAINING_PYTHON} ${SGALIGN_SOURCE_ROOT}/tests/training/test_parity.py
                 $<TARGET_FILE:sgalign> ${SGALIGN_SOURCE_ROOT})
add_test(NAME training_smoke
         COMMAND ${SGALIGN_TRAINING_PYTHON} ${SGALIGN_SOURCE_ROOT}/tests/training/test_smoke.py
                 $<TARGET_FILE:sgalign> ${SGALIGN_SOURCE_ROOT})
set_tests_properties(training_units training_parity training_smoke PROPERTIES TIMEOUT 600
                     ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
