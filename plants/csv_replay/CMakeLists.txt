fdi_add_plugin(csv_replay SOURCES csv_replay.cpp)
