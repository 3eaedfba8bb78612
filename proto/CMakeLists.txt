# Generated protobuf and gRPC code, in its own library so that it is compiled once.
#   sgalign_proto: sgalign/v1/sgalign.{pb,grpc.pb}.h (public API), sgalign/internal/task.pb.h
#   sgalign_proto_scene: sgalign.v1.SceneGraph <-> sgalign::SceneGraph (scene_graph_proto.h),
#     for the service and its client alike
set(SGALIGN_PROTOS
  ${CMAKE_CURRENT_SOURCE_DIR}/sgalign/v1/sgalign.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/sgalign/internal/task.proto)

add_library(sgalign_proto STATIC ${SGALIGN_PROTOS})
target_link_libraries(sgalign_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
# Generated code is not ours to keep warning-free: its headers are included as system headers.
target_include_directories(sgalign_proto SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET sgalign_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET sgalign_proto LANGUAGE grpc
  PROTOS ${CMAKE_CURRENT_SOURCE_DIR}/sgalign/v1/sgalign.proto
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>")

sgalign_library(sgalign_proto_scene
  SOURCES scene_graph_proto.cpp
  PUBLIC_DEPS sgalign_core sgalign_proto)
