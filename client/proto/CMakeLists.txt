# grpc.health.v1 client stub: Debian's libgrpc++ serves the protocol but ships no client header.
# (A CMakeLists of its own: CMake 3.25's protobuf_generate names outputs relative to the
# current source directory, which must therefore be the import root.)
add_library(lander_health_proto grpc/health/v1/health.proto)
target_link_libraries(lander_health_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_include_directories(lander_health_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET lander_health_proto LANGUAGE cpp)
protobuf_generate(TARGET lander_health_proto LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=\$<TARGET_FILE:gRPC::grpc_cpp_plugin>")
