cmake_minimum_required(VERSION 3.25)
project(lunar_lander_service VERSION 0.1.0 LANGUAGES CXX)

# ---- Build options -------------------------------------------------------------------------
option(LANDER_BUILD_TESTS "Build the GoogleTest suites and register them with CTest" ON)
option(LANDER_BUILD_BENCHMARKS "Build the benchmark programs" ON)
option(LANDER_ENABLE_SANITIZERS "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(LANDER_ENABLE_TSAN "Build with ThreadSanitizer (exclusive with LANDER_ENABLE_SANITIZERS)" OFF)
option(LANDER_BUILD_FUZZERS "Build the libFuzzer targets of tests/fuzz (clang only; ASan+UBSan)" OFF)
# x86-64-v3 (AVX2 + FMA) runs on any machine of the last decade and is what the Docker images
# use; "native" is for local benchmarking only (a native binary may die with SIGILL elsewhere).
set(LANDER_ARCH "x86-64-v3" CACHE STRING "Value of -march (empty for the compiler default)")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

add_compile_options(-Wall -Wextra -Wpedantic -Wno-unused-parameter)
if(LANDER_ARCH AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  add_compile_options(-march=${LANDER_ARCH})
endif()
# Eigen must never spawn threads of its own: the trainer parallelises across envs.
add_compile_definitions(EIGEN_DONT_PARALLELIZE)
# Sanitizer builds (scripts/test.sh makes one of each, with clang, -O1 and line tables only):
# every report is fatal (-fno-sanitize-recover=all), so a finding cannot scroll by unnoticed.
if(LANDER_ENABLE_SANITIZERS AND LANDER_ENABLE_TSAN)
  message(FATAL_ERROR "LANDER_ENABLE_SANITIZERS and LANDER_ENABLE_TSAN are exclusive")
endif()
if(LANDER_ENABLE_SANITIZERS)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
elseif(LANDER_ENABLE_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
# Fuzzing: everything is instrumented for coverage (fuzzer-no-link) and built under ASan+UBSan;
# only the fuzz executables link libFuzzer itself (-fsanitize=fuzzer, in tests/fuzz).
if(LANDER_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR
      "LANDER_BUILD_FUZZERS needs clang (libFuzzer), but the C++ compiler is "
      "${CMAKE_CXX_COMPILER_ID}. Configure a fresh build folder with -DCMAKE_CXX_COMPILER=clang++ "
      "(Debian: apt-get install clang libclang-rt-14-dev).")
  elseif(LANDER_ENABLE_TSAN)
    message(FATAL_ERROR "LANDER_BUILD_FUZZERS uses ASan+UBSan and cannot be combined with LANDER_ENABLE_TSAN")
  endif()
  add_compile_options(-fsanitize=address,undefined -fsanitize=fuzzer-no-link -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---- Dependencies (all Debian bookworm packages; see scripts/install-deps.sh) --------------
find_package(Threads REQUIRED)  # before gRPC: its config links Threads::Threads without finding it
find_package(box2d 2.4 CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Protobuf REQUIRED)           # module mode: Debian ships no protobuf CMake config
find_package(gRPC 1.51 CONFIG REQUIRED)
find_package(prometheus-cpp CONFIG REQUIRED)  # no version file in Debian's package
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_package(GIF REQUIRED)

if(LANDER_BUILD_TESTS OR LANDER_BUILD_FUZZERS)
  enable_testing()
endif()
if(LANDER_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# ---- The parts (dependency arrows: trainer -> client -> proto, server -> sim) ---------------
add_subdirectory(server/sim)
add_subdirectory(server/render)
foreach(part proto server client trainer)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
if(LANDER_BUILD_TESTS)
  add_subdirectory(tests)  # tests/fuzz among them when LANDER_BUILD_FUZZERS is on
  add_subdirectory(python)  # the Python client package and its tests
elseif(LANDER_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
