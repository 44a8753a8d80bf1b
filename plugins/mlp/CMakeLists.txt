fdi_add_plugin(mlp SOURCES mlp.cpp network.cpp train.cpp model_file.cpp)
fdi_add_plugin_test(mlp SOURCES network_test.cpp train_test.cpp model_file_test.cpp mlp_test.cpp)
