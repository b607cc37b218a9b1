// Entry point of every target test image: runs the tests the static constructors registered.
#include <gtest/gtest.h>

int main() { return ::testing::internal::RunAllTests(); }
