# Header-only pieces shared by the stages (B-spline basis, deterministic parallel loops).
add_library(spt_common_headers INTERFACE)
target_include_directories(spt_common_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_common_headers INTERFACE Threads::Threads)
target_link_libraries(spt_common_headers INTERFACE spt_document CLI11::CLI11)
target_compile_definitions(spt_common_headers INTERFACE SPLINETREE_VERSION="${PROJECT_VERSION}")

# Image I/O through OpenImageIO (all formats in, PNG/TIFF/PNM/EXR out) and the colour model.
add_library(spt_image STATIC src/image_io.cpp)
target_include_directories(spt_image PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_image PUBLIC spt_document PRIVATE OpenImageIO::OpenImageIO PkgConfig::XXHASH)
