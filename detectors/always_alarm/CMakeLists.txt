fdi_add_plugin(always_alarm SOURCES always_alarm.cpp)
fdi_add_plugin_test(always_alarm SOURCES always_alarm_test.cpp)
