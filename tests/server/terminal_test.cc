// What the headless commands print: the line after a usage error and the progress bar's ETA.
#include "server/cli/terminal.h"

#include <gtest/gtest.h>

namespace nonholo {
namespace {

TEST(SeeHelp, AsGitPrintsIt) {
  EXPECT_EQ(SeeHelp("study"), "see 'nonholo study --help'\n");
  EXPECT_EQ(SeeHelp(""), "see 'nonholo --help'\n");
}

TEST(FormatEta, TheTimeLeftAtTheRateSinceTheStart) {
  // A quarter done in 10 s: 30 s left; from a resumed 50 %, 60 % in 10 s: 40 s left.
  EXPECT_EQ(FormatEta(0.0, 0.25, 10.0), "ETA 30 s");
  EXPECT_EQ(FormatEta(0.5, 0.6, 10.0), "ETA 40 s");
  EXPECT_EQ(FormatEta(0.0, 0.1, 20.0), "ETA 3 min 00 s");
  EXPECT_EQ(FormatEta(0.0, 0.01, 100.0), "ETA 2 h 45 min");
  EXPECT_EQ(FormatEta(0.3, 0.3, 5.0), "");  // no progress since the start: no rate
  EXPECT_EQ(FormatEta(0.0, 0.5, 0.0), "");
}

}  // namespace
}  // namespace nonholo
