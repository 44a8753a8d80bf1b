fdi_add_plugin(difference SOURCES difference.cpp)
