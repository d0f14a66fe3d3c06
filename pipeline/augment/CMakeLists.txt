# Augmentation library (DESIGN.md §4.5, the paper's §4.3): seeded per-control-point perturbations
# of a document's splines, reusable by `edit` as a "perturb" operation.
add_library(spt_augment STATIC src/augment.cpp)
target_include_directories(spt_augment PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_augment PUBLIC spt_document)
# Same rounding everywhere (no fused multiply-add): the draws and transforms are reproducible.
target_compile_options(spt_augment PRIVATE -ffp-contract=off)

# Stage: the `augment` tool over the library.
splinetree_tool(splinetree-augment src/main.cpp)
target_link_libraries(splinetree-augment PRIVATE spt_augment spt_render_image spt_format spt_common_headers)
