# The page to watch training (docker/prometheus/consoles/lander.html), loaded in headless
# chromium from Debian's prometheus after a short real training against a real server. Needs
# prometheus and chromium (scripts/install-deps.sh). The screenshot it takes is the one
# docs/images/training-page.png was made from (copy it there when the page changes).
find_program(LANDER_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(LANDER_PYTHON3 python3)
add_test(NAME monitoring.training_page
         COMMAND ${LANDER_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/training_page_test.py
                 ${PROJECT_SOURCE_DIR} $<TARGET_FILE:lander-server> $<TARGET_FILE:lander-train>
                 ${CMAKE_CURRENT_BINARY_DIR}/training_page
                 ${CMAKE_CURRENT_BINARY_DIR}/training-page.png)
set_tests_properties(monitoring.training_page PROPERTIES LABELS integration TIMEOUT 420)
