# The wire contract: C++ messages and gRPC stubs generated from lander/v1/lander.proto.
add_library(lander_proto lander/v1/lander.proto)
target_link_libraries(lander_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_include_directories(lander_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET lander_proto LANGUAGE cpp IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
protobuf_generate(TARGET lander_proto LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=\$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
