# The make-style driver (DESIGN.md §4.7): manifest, DAG, keys, cache, scheduler, report.
add_library(spt_make STATIC
  src/manifest.cpp
  src/plan.cpp
  src/run.cpp
  src/report.cpp)
target_include_directories(spt_make PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_make
  PUBLIC nlohmann_json::nlohmann_json spt_document
  PRIVATE spt_common_headers PkgConfig::XXHASH Threads::Threads)
target_compile_definitions(spt_make PRIVATE SPLINETREE_VERSION="${PROJECT_VERSION}")

# The image steps (SSIM, thumbnails) through OpenImageIO, in their own library and tool so that the
# driver does not load OpenImageIO's hundreds of shared libraries (a fully cached run stays fast).
add_library(spt_make_metrics STATIC src/metrics.cpp)
target_include_directories(spt_make_metrics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_make_metrics PUBLIC nlohmann_json::nlohmann_json PRIVATE spt_image OpenImageIO::OpenImageIO)

splinetree_tool(splinetree-make src/main.cpp)
target_link_libraries(splinetree-make PRIVATE spt_make spt_edit spt_common_headers)
splinetree_tool(splinetree-make-metrics src/metrics_main.cpp)
target_link_libraries(splinetree-make-metrics PRIVATE spt_make_metrics spt_common_headers)
