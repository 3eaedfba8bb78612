# The method's library, one folder a concept:
#   core/        scene-graph model, Status, predicates, validation
#   io/          loaders and writers: project JSON, 3RScan/3DSSG, data.npy, PLY
#   preprocess/  farthest point sampling and the model's input features (method.md section 2)
#   generator/   the 3RScan-like benchmark generator (benchmark.md)
#   dataset/     reads a generated (or real) benchmark: splits, sub-scenes, pairs, noise sets
#   model/       SGAligner inference (method.md section 3)
#   matching/    node matching from embeddings: similarities, top-K, overlap score
#   geometry/    registration from object matches, coarse verification, mosaicking, their metrics
#   eval/        the paper's metrics and the evaluation report
#   pipeline/    what a worker runs per job kind: features -> model -> matching -> geometry
add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(preprocess)
add_subdirectory(generator)
add_subdirectory(dataset)
add_subdirectory(model)
add_subdirectory(matching)
add_subdirectory(geometry)
add_subdirectory(eval)
add_subdirectory(pipeline)
