# Per-branch least-squares B-spline fitting of (x, y, r) samples (DESIGN.md 4.3).
add_library(spt_splines STATIC src/spline_fit.cpp)
target_include_directories(spt_splines PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_splines PUBLIC spt_common_headers)
