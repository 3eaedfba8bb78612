# Test suites mirror the source folders. Each subfolder registers its executables with
# sgalign_test() (cmake/SgalignWarnings.cmake).
add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(preprocess)
add_subdirectory(generator)
add_subdirectory(dataset)
add_subdirectory(model)
add_subdirectory(training)  # PyTorch training: units, C++ parity, smoke run (tests/training)
add_subdirectory(matching)
add_subdirectory(geometry)
add_subdirectory(eval)
add_subdirectory(pipeline)
add_subdirectory(service)
