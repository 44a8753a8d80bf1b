fdi_add_plugin(ship_propulsion SOURCES ship_propulsion.cpp ship_model.cpp scenario.cpp)
fdi_add_plugin_test(ship_propulsion SOURCES ship_model_test.cpp scenario_test.cpp ship_propulsion_test.cpp)
