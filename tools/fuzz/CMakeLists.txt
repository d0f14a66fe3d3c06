# libFuzzer target for the container reader: only with -DSPLINETREE_FUZZ=ON and clang++.
# Self-contained: it compiles the format sources again with coverage instrumentation.
if(NOT SPLINETREE_FUZZ)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "SPLINETREE_FUZZ needs clang++ (CXX=clang++); fuzz targets skipped")
  return()
endif()

set(SPT_FORMAT_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../../format)
add_library(spt_format_fuzz STATIC ${SPT_FORMAT_DIR}/src/container.cpp ${SPT_FORMAT_DIR}/src/cp_codec.cpp
            ${SPT_FORMAT_DIR}/src/shared_splines.cpp)
target_include_directories(spt_format_fuzz PUBLIC ${SPT_FORMAT_DIR}/include)
target_link_libraries(spt_format_fuzz PUBLIC nlohmann_json::nlohmann_json zstd::libzstd_shared PkgConfig::XXHASH draco::draco)
target_compile_options(spt_format_fuzz PRIVATE -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)

add_executable(fuzz_deserialize fuzz_deserialize.cpp)
target_link_libraries(fuzz_deserialize PRIVATE spt_format_fuzz PkgConfig::XXHASH)
target_compile_options(fuzz_deserialize PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
target_link_options(fuzz_deserialize PRIVATE -fsanitize=fuzzer,address,undefined)

# The ~20 s fuzz runs are registered in tests/format/CMakeLists.txt (add_test needs
# enable_testing(), which the top level calls after tools/).
set(SPT_FUZZ_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus CACHE INTERNAL "")
