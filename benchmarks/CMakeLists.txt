# Benchmark programs (Google Benchmark). Figures they produce are recorded in docs/.
add_subdirectory(preprocess)
add_subdirectory(model)
add_subdirectory(geometry)
add_subdirectory(service)
add_subdirectory(generator)
add_subdirectory(mosaic)
