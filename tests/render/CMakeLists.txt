# lander_render: frames against Gymnasium's, particles and render-mode invariance, PNG and GIF.
add_executable(render_tests
  frame_fidelity_test.cc
  frame_renderer_test.cc
  gif_recorder_test.cc
  particles_test.cc
  recording_test.cc
)
target_link_libraries(render_tests PRIVATE lander_render lander_sim box2d::box2d GIF::GIF
                                           nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(render_tests PRIVATE LANDER_TEST_DATA_DIR="${LANDER_TEST_DATA_DIR}")
gtest_discover_tests(render_tests PROPERTIES LABELS unit)

# The Render RPC over a real lander-server on loopback (unary and Session).
add_executable(render_rpc_tests render_rpc_test.cc)
target_link_libraries(render_rpc_tests PRIVATE lander_render lander_test_support lander_proto
                                               gRPC::grpc++ GTest::gtest_main)
gtest_discover_tests(render_rpc_tests PROPERTIES LABELS integration TIMEOUT 120)

# lander-client play --record, lander-train eval --record and RemoteVectorEnv::Render against a
# real lander-server.
add_executable(render_record_tests record_cli_test.cc)
target_link_libraries(render_record_tests PRIVATE lander_render lander_client lander_test_support
                                                  GTest::gtest_main)
target_compile_definitions(render_record_tests
  PRIVATE LANDER_CLIENT_BINARY="$<TARGET_FILE:lander-client>"
          LANDER_TRAIN_BINARY="$<TARGET_FILE:lander-train>")
add_dependencies(render_record_tests lander-client lander-server lander-train)
gtest_discover_tests(render_record_tests PROPERTIES LABELS integration TIMEOUT 120)
