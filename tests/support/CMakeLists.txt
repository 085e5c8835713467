# lander_test_support: helpers every test suite may use to run a real lander-server on
# ephemeral loopback ports (ServerProcess), to read its Prometheus endpoint and to lint a scrape
# with promtool.
add_library(lander_test_support STATIC server_process.cc promtool.cc)
target_compile_definitions(lander_test_support PRIVATE PROMTOOL_PATH="/usr/bin/promtool")
target_include_directories(lander_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lander_test_support PUBLIC lander_sim lander_metrics_scrape)
if(TARGET lander-server)
  target_compile_definitions(lander_test_support
    PRIVATE LANDER_SERVER_BINARY_PATH="$<TARGET_FILE:lander-server>")
  # Tests linking this need the server binary built first.
  add_dependencies(lander_test_support lander-server)
else()
  target_compile_definitions(lander_test_support
    PRIVATE LANDER_SERVER_BINARY_PATH="${CMAKE_BINARY_DIR}/server/lander-server")
endif()
