# The in-memory document model (header only).
add_library(spt_document INTERFACE)
target_include_directories(spt_document INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_document INTERFACE nlohmann_json::nlohmann_json)
# spt_format (container reader/writer, control-point coders) is defined below.

add_library(spt_format STATIC src/container.cpp src/cp_codec.cpp src/shared_splines.cpp)
target_link_libraries(spt_format PUBLIC spt_document PRIVATE zstd::libzstd_shared PkgConfig::XXHASH draco::draco Threads::Threads)
set_target_properties(spt_format PROPERTIES POSITION_INDEPENDENT_CODE ON)
