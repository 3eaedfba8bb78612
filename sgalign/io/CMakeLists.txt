# Loaders and writers: project JSON scene graphs, 3RScan/3DSSG, networkx node-link JSON, data.npy,
# PLY (docs/file-formats.md).
sgalign_library(sgalign_io
  SOURCES file_io.cpp scalar_type.cpp class_names.cpp labelled_cloud.cpp ply.cpp npy.cpp json_util.cpp
          scene_json.cpp rscan.cpp node_link.cpp load_any.cpp
  PUBLIC_DEPS sgalign_core
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
