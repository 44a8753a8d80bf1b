fdi_add_plugin(page_hinkley SOURCES page_hinkley.cpp)
fdi_add_plugin_test(page_hinkley SOURCES page_hinkley_test.cpp)
