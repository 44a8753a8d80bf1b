fdi_add_plugin(never_alarm SOURCES never_alarm.cpp)
fdi_add_plugin_test(never_alarm SOURCES never_alarm_test.cpp)
