fdi_add_plugin(glr SOURCES glr.cpp)
fdi_add_plugin_test(glr SOURCES glr_test.cpp)
