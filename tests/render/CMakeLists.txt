# lander_render: frames against Gymnasium's, particles and render-mode invariance, PNG and GIF.
add_executable(render_tests
  frame_fidelity_test.cc
  frame_renderer_test.cc
  gif_recorder_test.cc
  particles_test.cc
)
target_link_libraries(render_tests PRIVATE lander_render lander_sim box2d::box2d GIF::GIF
                                           nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(render_tests PRIVATE LANDER_TEST_DATA_DIR="${LANDER_TEST_DATA_DIR}")
gtest_discover_tests(render_tests PROPERTIES LABELS unit)
