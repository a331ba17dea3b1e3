// The DDS test binary doubles as the child process some tests start (argv[1] == "--child"),
// so a test can kill -9 a real, separate DDS participant.
#include <gtest/gtest.h>

int run_child(int argc, char** argv);

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "--child") return run_child(argc, argv);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
