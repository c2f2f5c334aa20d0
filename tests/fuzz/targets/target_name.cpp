// The target of one fuzz program (DYNGRAPH_FUZZ_TARGET, set per program by tests/fuzz/extra.cmake).
extern const char* const dyngraph_fuzz_target_name;
const char* const dyngraph_fuzz_target_name = DYNGRAPH_FUZZ_TARGET;
