# The simulator: Gymnasium's LunarLander-v3 on Box2D 2.4.1. No gRPC in here.
add_library(lander_sim
  status.cc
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

add_executable(lander-sim tools/lander_sim_main.cc tools/replay.cc tools/sim_bench.cc)
target_link_libraries(lander-sim PRIVATE lander_sim CLI11::CLI11 nlohmann_json::nlohmann_json)
install(TARGETS lander-sim RUNTIME DESTINATION bin)
