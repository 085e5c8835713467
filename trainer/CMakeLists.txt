# The trainer: networks on Eigen (header-only, templated on the scalar so that gradient checks
# can run in double), the PPO algorithms, and lander-train.
add_library(lander_nn INTERFACE)
target_include_directories(lander_nn INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(lander_nn INTERFACE Eigen3::Eigen)
