# The service: env registry, sessions, gRPC service and metrics (lander_service), and the
# lander-server executable. The simulator (server/sim) is added by the top-level CMakeLists.
find_package(spdlog CONFIG REQUIRED)
find_package(OpenSSL REQUIRED)  # SHA-256, constant-time compare, PEM checks (gRPC links it too)

# The --auth-tokens parser alone (a pure function of the file's text), for tests and fuzzing.
add_library(lander_token_file STATIC auth/token_file.cc)
target_include_directories(lander_token_file PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lander_token_file PUBLIC lander_sim)

add_library(lander_service STATIC
  auth/authenticator.cc
  env_registry.cc
  listen_address.cc
  security_setup.cc
  lander_service.cc
  memory_trimmer.cc
  process_metrics.cc
  proto_convert.cc
  render_frame.cc
  request_runner.cc
  resume.cc
  server_metrics.cc
  session_reactor.cc
  tls_server.cc
)
target_include_directories(lander_service PUBLIC ${PROJECT_SOURCE_DIR})
# What BuildId() (server/resume.h) names besides the compiler, which the source knows.
set_source_files_properties(resume.cc PROPERTIES COMPILE_DEFINITIONS
  "LANDER_BUILD_ARCH=\"${CMAKE_SYSTEM_PROCESSOR} -march=${LANDER_ARCH}\";LANDER_BUILD_TYPE=\"${CMAKE_BUILD_TYPE}\"")
target_link_libraries(lander_service PUBLIC
  lander_sim lander_token_file lander_render lander_proto gRPC::grpc++ protobuf::libprotobuf
  prometheus-cpp::core prometheus-cpp::pull spdlog::spdlog CLI11::CLI11 OpenSSL::SSL OpenSSL::Crypto)

# Shared with lander-train: stops a metrics Exposer without civetweb's 2 s accept quantum.
add_library(lander_exposer_stop STATIC exposer_stop.cc)
target_include_directories(lander_exposer_stop PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lander_exposer_stop PUBLIC prometheus-cpp::pull Threads::Threads)

add_executable(lander-server main.cc)
target_link_libraries(lander-server PRIVATE
  lander_service lander_exposer_stop gRPC::grpc++_reflection prometheus-cpp::pull CLI11::CLI11 spdlog::spdlog)
install(TARGETS lander-server RUNTIME DESTINATION bin)

# The server-side costs of resumable envs: rebuild time and journal overhead (docs/server.md).
add_executable(lander_resume_bench bench/resume_bench.cc)
target_link_libraries(lander_resume_bench PRIVATE lander_service CLI11::CLI11 spdlog::spdlog)
