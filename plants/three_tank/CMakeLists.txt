fdi_add_plugin(three_tank SOURCES three_tank.cpp tank_model.cpp)
fdi_add_plugin_test(three_tank SOURCES tank_model_test.cpp three_tank_test.cpp)
