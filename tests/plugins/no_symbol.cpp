// Test library named like a plugin (libfdi_no_symbol.so) but without the info symbol.

extern "C" __attribute__((visibility("default"))) int fdi_not_a_plugin() {
  return 42;
}
