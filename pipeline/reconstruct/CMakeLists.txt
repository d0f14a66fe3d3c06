# Rendering library (DESIGN.md §4.4): spline-tree channel -> image, region re-render, overlays.
add_library(spt_render STATIC
  src/sample.cpp
  src/disc_rows.cpp
  src/render.cpp
  src/shape_cache.cpp
  src/interpolate.cpp
  src/overlay.cpp)
target_include_directories(spt_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_render PUBLIC spt_document spt_common_headers)
# The disc predicate must round identically everywhere (naive and span renderers).
# -fno-math-errno / -fno-trapping-math let sqrt and selects vectorize (IEEE results unchanged).
target_compile_options(spt_render PRIVATE -O3 -ffp-contract=off -fno-math-errno -fno-trapping-math)

# Whole documents to image files (rendering + colour conversion + image writer).
add_library(spt_render_image STATIC src/render_image.cpp)
target_include_directories(spt_render_image PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_render_image PUBLIC spt_render spt_image)

# Stage: the `reconstruct` tool over the rendering library.
splinetree_tool(splinetree-reconstruct src/main.cpp)
target_link_libraries(splinetree-reconstruct PRIVATE spt_render_image spt_tree spt_format spt_image spt_common_headers)
