fdi_add_plugin(ship_propulsion SOURCES ship_propulsion.cpp ship_model.cpp scenario.cpp)
