fdi_add_plugin(difference SOURCES difference.cpp)
fdi_add_plugin_test(difference SOURCES difference_test.cpp)
