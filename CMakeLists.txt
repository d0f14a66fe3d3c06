cmake_minimum_required(VERSION 3.25)
project(splinetree VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SPLINETREE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SPLINETREE_TESTS "Build the test suite" ON)
option(SPLINETREE_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(SPLINETREE_BENCH "Build the benchmarks in tools/bench" ON)

add_compile_options(-Wall -Wextra -Werror)
if(SPLINETREE_SANITIZE)
  # -O0 (after the build type's -O3) for the code that is option handling, JSON and glue, which
  # is most of the compile; the libraries whose loops the tests run hard get -O1, the level the
  # sanitizers' documentation suggests (SANITIZED_AT_O1 below), and spt_render keeps its own -O3
  # (its kernels are worth checking at the optimization they ship with). Asserts stay on.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all -O0 -UNDEBUG)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenImageIO CONFIG REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
find_package(draco CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(zstd CONFIG REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(XXHASH REQUIRED IMPORTED_TARGET libxxhash)

set(SPLINETREE_VERSION ${PROJECT_VERSION})
include(GNUInstallDirs)
# Every executable lands in build/bin, so `splinetree STAGE` finds its stages before install too.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# A tool: a thin shell over its stage library, installed into bin.
function(splinetree_tool name)
  add_executable(${name} ${ARGN})
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endfunction()

add_subdirectory(format)
add_subdirectory(pipeline)
add_subdirectory(tools)
if(SPLINETREE_SANITIZE)
  set(SANITIZED_AT_O1 spt_tree spt_skeleton spt_skeletonize_stage spt_splines spt_fit_stage spt_pack spt_format
                      spt_augment spt_make_metrics spt_icicle)
  foreach(lib ${SANITIZED_AT_O1})
    target_compile_options(${lib} PRIVATE -O1)
  endforeach()
endif()
if(SPLINETREE_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
