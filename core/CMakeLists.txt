# One library per area; each area's CMakeLists.txt defines toonstyle::<area>.
foreach(area skeleton motion io factorization store deform raster tracking sample eval style plot harness)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
