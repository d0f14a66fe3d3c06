# One small library per stage, and the stage executable as a thin shell over it.
foreach(stage common tree skeletonize fit-splines pack reconstruct encode edit icicle augment make)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/CMakeLists.txt)
    add_subdirectory(${stage})
  endif()
endforeach()
