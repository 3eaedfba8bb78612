# The Python client (package sgalign_client, pure Python) and its gRPC stubs, generated from the
# proto with Debian's protoc and grpc_python_plugin (package protobuf-compiler-grpc) into
# <build>/client/python/sgalign/v1/. Debian's python3-grpc-tools is not used: its bundled protoc
# predates proto3 `optional` fields and refuses the proto (docs/service.md, "Python client").
find_program(SGALIGN_GRPC_PYTHON_PLUGIN grpc_python_plugin)
if(NOT SGALIGN_GRPC_PYTHON_PLUGIN)
  message(STATUS "grpc_python_plugin not found (protobuf-compiler-grpc): no Python stubs")
  return()
endif()

set(proto ${SGALIGN_SOURCE_ROOT}/proto/sgalign/v1/sgalign.proto)
set(stubs ${CMAKE_CURRENT_BINARY_DIR}/sgalign/v1/sgalign_pb2.py
          ${CMAKE_CURRENT_BINARY_DIR}/sgalign/v1/sgalign_pb2_grpc.py)
add_custom_command(
  OUTPUT ${stubs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}
  COMMAND protobuf::protoc -I ${SGALIGN_SOURCE_ROOT}/proto
          --python_out=${CMAKE_CURRENT_BINARY_DIR} --grpc_python_out=${CMAKE_CURRENT_BINARY_DIR}
          --plugin=protoc-gen-grpc_python=${SGALIGN_GRPC_PYTHON_PLUGIN} ${proto}
  DEPENDS ${proto}
  COMMENT "Python gRPC stubs of sgalign.v1"
  VERBATIM)
add_custom_target(sgalign_python_stubs ALL DEPENDS ${stubs})

# `cmake --install`: the package and the stubs side by side in Debian's site directory.
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/sgalign_client ${CMAKE_CURRENT_BINARY_DIR}/sgalign
        DESTINATION lib/python3/dist-packages
        PATTERN "__pycache__" EXCLUDE)
