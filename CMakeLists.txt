cmake_minimum_required(VERSION 3.25)
project(stewart_motion VERSION 0.1.0 LANGUAGES C CXX)

# Motion-platform control stack for a 6-3 Gough-Stewart platform.
# Layout: common/ (pure math and support libraries), services/ (thin mains),
# idl/ (topic types), tests/ (unit, CLI and integration tests; benchmarks).

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# Link-time optimisation across the common/ libraries (the hot path spans several of them).
include(CheckIPOSupported)
check_ipo_supported(RESULT stewart_ipo_supported OUTPUT stewart_ipo_output LANGUAGES CXX)
if(stewart_ipo_supported AND CMAKE_BUILD_TYPE STREQUAL "Release")
  set(CMAKE_INTERPROCEDURAL_OPTIMIZATION ON)
endif()
# No code reads errno after a math call; without it sqrt is a single instruction.
add_compile_options(-fno-math-errno)
# Eigen's "strong" inlines are plain `inline` on g++, which left 6-vector sums and differences
# as calls on the hot paths (4 % of a simulated period in one assignment); forced, the paper
# case runs 7 % faster with the same results bit for bit (docs/benchmarks.md).
add_compile_definitions("EIGEN_STRONG_INLINE=inline __attribute__((always_inline))")

option(STEWART_WERROR "Treat compiler warnings as errors" OFF)
option(STEWART_BUILD_BENCHMARKS "Build the Google Benchmark executables" ON)
set(SANITIZER "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")

# Applies the project's warning set to a target (ros2_control's list).
function(stewart_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
                                           -Wconversion)
  if(STEWART_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

if(SANITIZER)
  add_compile_options(-fsanitize=${SANITIZER} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${SANITIZER})
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(GTest REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(Protobuf REQUIRED)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(Threads REQUIRED)
if(STEWART_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

enable_testing()

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(services)
add_subdirectory(tests)
