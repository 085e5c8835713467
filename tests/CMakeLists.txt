# Test suites, one folder per part. Labels: unit (fast), slow (statistics over many episodes),
# integration (real lander-server processes on loopback), docker (images and the compose stack).
set(LANDER_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)

file(GLOB lander_test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${lander_test_dirs})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
