// A shared library that is not a priorlab plugin (no entry point).
extern "C" __attribute__((visibility("default"))) int not_a_plugin() { return 42; }
