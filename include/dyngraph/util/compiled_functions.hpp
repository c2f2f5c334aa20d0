#pragma once
/// \file
/// Separate compilation of dyngraph's heavy non-template functions (the forecast readers and writers, the lane
/// graph, the metrics): with the optional `dyngraph::compiled` library they are compiled once, instead of at
/// `-O3` in every translation unit that calls them.
///
/// Such a function is declared with DYNGRAPH_DECL and its body is guarded where it stands:
///
///     DYNGRAPH_DECL LaneGraph build_lane_graph(const LaneMap& map, const LaneGraphOptions& options = {})
///     #if DYNGRAPH_FUNCTION_BODIES
///     { ... }
///     #else
///     ;
///     #endif
///
/// - plain header-only use (DYNGRAPH_COMPILED not defined): DYNGRAPH_DECL is `inline` and the bodies are
///   compiled where they are used, as in any header-only library;
/// - with DYNGRAPH_COMPILED defined (the `dyngraph::compiled` CMake target defines it for everything that links
///   it): the functions are ordinary external declarations and the bodies are skipped. The one library source
///   that defines DYNGRAPH_COMPILED_FUNCTION_BODIES before its includes (compiled/forecast.cpp) compiles them.
/// All translation units of one program must agree on DYNGRAPH_COMPILED (a function is inline in all of them or
/// in none), which linking the target takes care of.
/// A member function is declared in its class without `inline` and defined after the class inside
/// `#if DYNGRAPH_FUNCTION_BODIES ... #endif` as `DYNGRAPH_DECL void Class::f() const { ... }`.

#if defined(DYNGRAPH_COMPILED)
#define DYNGRAPH_DECL
#else
#define DYNGRAPH_DECL inline
#endif

#if !defined(DYNGRAPH_COMPILED) || defined(DYNGRAPH_COMPILED_FUNCTION_BODIES)
#define DYNGRAPH_FUNCTION_BODIES 1
#else
#define DYNGRAPH_FUNCTION_BODIES 0
#endif
