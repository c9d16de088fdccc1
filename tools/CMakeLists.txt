# Build-time helper programs (not installed): generators for the committed demo assets.
file(GLOB T2S_TOOL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
foreach(src ${T2S_TOOL_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE t2s_io t2s_ref) # t2s_ref: the mesh primitives (geom/shapes)
endforeach()
