# Per-branch least-squares B-spline fitting of (x, y, r) samples (DESIGN.md 4.3).
add_library(spt_splines STATIC src/spline_fit.cpp)
target_include_directories(spt_splines PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_splines PUBLIC spt_common_headers)

# Stage 3: every skeleton branch -> clamped B-splines (SPLN).
add_library(spt_fit_stage STATIC src/fit_stage.cpp)
target_include_directories(spt_fit_stage PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_fit_stage PUBLIC spt_splines spt_document spt_common_headers PRIVATE PkgConfig::XXHASH)
splinetree_tool(splinetree-fit-splines src/main.cpp)
target_link_libraries(splinetree-fit-splines PRIVATE spt_fit_stage spt_format spt_common_headers)
