// Tests of the mlp plugin: written next.
#include <gtest/gtest.h>
