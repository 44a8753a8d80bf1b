fdi_add_plugin(csv_replay SOURCES csv_replay.cpp)
fdi_add_plugin_test(csv_replay SOURCES csv_replay_test.cpp)
