# The API: toonstyle.v1 messages and services, compiled to one library.
set(PROTO_FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/toonstyle/v1/common.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/toonstyle/v1/extractor.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/toonstyle/v1/model.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/toonstyle/v1/renderer.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/grpc/health/v1/health.proto)

add_library(toonstyle_proto ${PROTO_FILES})
add_library(toonstyle::proto ALIAS toonstyle_proto)
target_link_libraries(toonstyle_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_include_directories(toonstyle_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})

protobuf_generate(TARGET toonstyle_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
get_target_property(grpc_cpp_plugin gRPC::grpc_cpp_plugin LOCATION)
protobuf_generate(TARGET toonstyle_proto LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=${grpc_cpp_plugin}"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
