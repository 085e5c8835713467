# The simulator: Gymnasium's LunarLander-v3 on Box2D 2.4.1. No gRPC in here.
add_library(lander_sim
  status.cc
  vector_env.cc
  numpy_random.cc
  lunar_lander_spec.cc
  lunar_lander.cc
  heuristic.cc
  env_batch.cc
  worker_pool.cc
  local_vector_env.cc
)
target_include_directories(lander_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lander_sim PUBLIC box2d::box2d Threads::Threads)

# Replay, heuristic statistics and the physics benchmark: shared by lander-sim and the tests.
add_library(lander_sim_tools tools/replay.cc tools/heuristic_eval.cc tools/sim_bench.cc)
target_link_libraries(lander_sim_tools PUBLIC lander_sim PRIVATE nlohmann_json::nlohmann_json)

add_executable(lander-sim tools/lander_sim_main.cc)
target_link_libraries(lander-sim PRIVATE lander_sim_tools CLI11::CLI11 nlohmann_json::nlohmann_json)
install(TARGETS lander-sim RUNTIME DESTINATION bin)
