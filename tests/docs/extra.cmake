# Documentation checks: quoted code equals the compiled examples it quotes; example programs print what the docs
# say they print.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME docs_snippets_match_examples
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_snippets.py ${PROJECT_SOURCE_DIR})
if(DYNGRAPH_BUILD_EXAMPLES)
  # Hand-derived: agents 2 and 3 keep their states (rows 1 and 2 of snapshot 0), agent 4 is new and gets 0.
  add_test(NAME example_graph_tour COMMAND graph_tour)
  set_tests_properties(example_graph_tour PROPERTIES
    PASS_REGULAR_EXPRESSION "carried state rows: 2 3 0\nbatch of 2 graphs: 6 agents, 6 lane->agent edges; agent row 4 is from graph 1")
endif()
if(DYNGRAPH_BUILD_EXAMPLES)
  # The graph tour (./dev tour) end to end: 30 future steps at 10 steps per snapshot give 3 snapshots.
  add_test(NAME example_scene_graph_tour
    COMMAND scene_graph_tour --seed 3 --out ${CMAKE_CURRENT_BINARY_DIR}/scene_graph_tour_data)
  set_tests_properties(example_scene_graph_tour PROPERTIES PASS_REGULAR_EXPRESSION "batch +3 snapshots -> one graph")
endif()
if(DYNGRAPH_BUILD_EXAMPLES)
  # Hand-derived in the comments of examples/edges_tour.cpp.
  add_test(NAME example_edges_tour COMMAND edges_tour)
  set_tests_properties(example_edges_tour PROPERTIES PASS_REGULAR_EXPRESSION
    "within 12 m: 0->0 1->0 2->1 3->1 \\(dropped 0\\)\nclosest one: 0->0 2->1 \\(dropped 2\\)\ncandidates within 12 m: 1->0 \\(dropped 0\\)\nBFS from lane 1: 1 2 3\nreachable within 25 m: 0 \\(0 m\\) 1 \\(10 m\\) 2 \\(20 m\\)")
endif()
