# Icicle plots of the component trees and the pixel -> node chain (DESIGN.md §4.6, issue #7).
# src/font_data.hpp and src/colormap_data.hpp are generated once by the make_*.py scripts beside them.
add_library(spt_icicle STATIC src/layout.cpp src/scene.cpp src/draw.cpp src/locate.cpp)
target_include_directories(spt_icicle PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_icicle PUBLIC spt_document spt_render spt_common_headers)

# Stages: `icicle` (PNG/SVG plot, optionally beside the image) and `locate`.
splinetree_tool(splinetree-icicle src/icicle_main.cpp)
target_link_libraries(splinetree-icicle PRIVATE spt_icicle spt_render_image spt_tree spt_format spt_common_headers)
splinetree_tool(splinetree-locate src/locate_main.cpp)
target_link_libraries(splinetree-locate PRIVATE spt_icicle spt_format spt_common_headers)
