# The trainer: networks on Eigen (header-only, templated on the scalar so that gradient checks
# can run in double), the PPO algorithms, and lander-train.
find_package(spdlog CONFIG REQUIRED)
find_package(ZLIB REQUIRED)

add_library(lander_nn INTERFACE)
target_include_directories(lander_nn INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(lander_nn INTERFACE Eigen3::Eigen)

add_library(lander_trainer
  article.cc
  checkpoint.cc
  envs.cc
  evaluate.cc
  history.cc
  metrics.cc
  policy.cc
  ppo.cc
  push.cc
  rollout.cc
  state_io.cc
  train.cc
)
target_include_directories(lander_trainer PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lander_trainer
  PUBLIC lander_nn lander_sim nlohmann_json::nlohmann_json prometheus-cpp::core
         prometheus-cpp::pull
  PRIVATE lander_client lander_render prometheus-cpp::push spdlog::spdlog ZLIB::ZLIB)

add_executable(lander-train main.cc)
target_link_libraries(lander-train PRIVATE lander_trainer CLI11::CLI11 spdlog::spdlog)
install(TARGETS lander-train RUNTIME DESTINATION bin)

if(LANDER_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
