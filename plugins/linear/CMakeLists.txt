fdi_add_plugin(linear SOURCES linear.cpp model_file.cpp)
fdi_add_plugin_test(linear SOURCES linear_test.cpp)
