#pragma once
/// \file
/// Separate compilation of ProgD's long non-template functions (the configuration's JSON, the predictor's
/// batching, the training data pipeline and loop, the scene cache, the prediction bytes): with the optional
/// `dyngraph::progd_compiled` library they are compiled once, instead of at `-O3` in every translation unit of the
/// command, the tests and the benchmarks that calls them. The same pattern as dyngraph's own
/// (dyngraph/util/compiled_functions.hpp), keyed on PROGD_COMPILED:
///
///     PROGD_DECL Config config_from_json(const nlohmann::json& j)
///     #if PROGD_FUNCTION_BODIES
///     { ... }
///     #else
///     ;
///     #endif
///
/// - plain header-only use (PROGD_COMPILED not defined, the `dyngraph::progd` target): PROGD_DECL is `inline` and
///   the bodies are compiled where they are used;
/// - with PROGD_COMPILED defined (the `dyngraph::progd_compiled` target defines it for everything that links it):
///   the functions are ordinary external declarations and the bodies are skipped. The one library source that
///   defines PROGD_COMPILED_FUNCTION_BODIES before its includes (progd_reference/compiled/functions.cpp) compiles
///   them.
/// A member function is declared in its class without `inline` and defined after the class inside
/// `#if PROGD_FUNCTION_BODIES ... #endif` as `PROGD_DECL void Class::f() const { ... }`.

#if defined(PROGD_COMPILED)
#define PROGD_DECL
#else
#define PROGD_DECL inline
#endif

#if !defined(PROGD_COMPILED) || defined(PROGD_COMPILED_FUNCTION_BODIES)
#define PROGD_FUNCTION_BODIES 1
#else
#define PROGD_FUNCTION_BODIES 0
#endif
