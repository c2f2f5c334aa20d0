# Every examples/*.cpp is one program named after its file. examples/consumer/ is a separate CMake project
# (built against an installed dyngraph by the install test), so it is not added here.
file(GLOB example_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src IN LISTS example_sources)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE dyngraph::forecast dyngraph::compiled dyngraph_warnings)
endforeach()
