# The C++ client: RemoteVectorEnv over a Session stream, unary helpers, health checks, and the
# lander-client command line (spec, health, play, bench).

add_subdirectory(proto)  # lander_health_proto

# A Prometheus endpoint read over plain HTTP (the tests and `lander-client load`).
add_library(lander_metrics_scrape STATIC metrics_scrape.cc)
target_include_directories(lander_metrics_scrape PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lander_metrics_scrape PUBLIC lander_sim)

add_library(lander_client
  channel.cc
  security.cc
  journal.cc
  lander_client.cc
  remote_vector_env.cc
  session.cc
  wire.cc
)
target_include_directories(lander_client PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lander_client PUBLIC lander_sim lander_proto lander_health_proto gRPC::grpc++)

add_executable(lander-client
  tools/lander_client_main.cc
  tools/bench.cc
  tools/bench_support.cc
  tools/fairness.cc
  tools/load.cc
  tools/play.cc
)
target_link_libraries(lander-client PRIVATE lander_client lander_metrics_scrape lander_render CLI11::CLI11
                                            nlohmann_json::nlohmann_json)
install(TARGETS lander-client RUNTIME DESTINATION bin)
