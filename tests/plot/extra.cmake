# Renders a progd plot figure with a real SVG renderer (rsvg-convert from librsvg2-bin, which ./dev installs)
# and checks the pixels where the figure draws agent boxes and prediction endpoints. A missing renderer fails.
if(DYNGRAPH_BUILD_PROGD)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  add_test(NAME plot_svg_render
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/plot/render_check.py $<TARGET_FILE:progd>
            ${CMAKE_CURRENT_SOURCE_DIR}/submission/data/TestMerge_val.csv ${CMAKE_CURRENT_BINARY_DIR}/plot_svg_render)
endif()
