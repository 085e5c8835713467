# The service: env registry, sessions, gRPC service and metrics (lander_service), and the
# lander-server executable. The simulator (server/sim) is added by the top-level CMakeLists.
find_package(spdlog CONFIG REQUIRED)

add_library(lander_service STATIC
  env_registry.cc
  lander_service.cc
  process_metrics.cc
  proto_convert.cc
  render_frame.cc
  request_runner.cc
  server_metrics.cc
  session_reactor.cc
)
target_include_directories(lander_service PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lander_service PUBLIC
  lander_sim lander_render lander_proto gRPC::grpc++ protobuf::libprotobuf
  prometheus-cpp::core spdlog::spdlog)

# Shared with lander-train: stops a metrics Exposer without civetweb's 2 s accept quantum.
add_library(lander_exposer_stop STATIC exposer_stop.cc)
target_include_directories(lander_exposer_stop PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lander_exposer_stop PUBLIC prometheus-cpp::pull Threads::Threads)

add_executable(lander-server main.cc)
target_link_libraries(lander-server PRIVATE
  lander_service lander_exposer_stop gRPC::grpc++_reflection prometheus-cpp::pull CLI11::CLI11 spdlog::spdlog)
install(TARGETS lander-server RUNTIME DESTINATION bin)
