# Renders a progd plot figure with headless chromium when chromium is installed (it is not in CI: the test then
# reports skipped through SKIP_RETURN_CODE 77).
if(DYNGRAPH_BUILD_PROGD)
  add_test(NAME plot_chromium_render
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/plot/render_with_chromium.sh $<TARGET_FILE:progd>
            ${CMAKE_CURRENT_SOURCE_DIR}/submission/data/TestMerge_val.csv ${CMAKE_CURRENT_BINARY_DIR}/plot_chromium_render)
  set_tests_properties(plot_chromium_render PROPERTIES SKIP_RETURN_CODE 77)
endif()
