#include "charanim/io/atomic_file.hpp"

#include <fstream>

#include <gtest/gtest.h>

#include "charanim/core/error.hpp"
#include "support/test_support.hpp"

namespace charanim {
namespace {

TEST(AtomicFile, NothingIsLeftWithoutCommit) {
  test::ScratchDir dir;
  {
    AtomicFile f(dir / "out.gif");
    EXPECT_EQ(f.temp_path().extension(), ".gif");
    std::ofstream(f.temp_path()) << "partial";
    EXPECT_EQ(dir.files().size(), 1u);
  }
  EXPECT_TRUE(dir.files().empty());
}

TEST(AtomicFile, CommitRenamesIntoPlace) {
  test::ScratchDir dir;
  write_file_atomic(dir / "r.json", "{}\n");
  EXPECT_EQ(dir.files(), std::vector<std::string>{"r.json"});
}

TEST(AtomicFile, MissingFolderIsAnInputError) {
  test::ScratchDir dir;
  try {
    AtomicFile f(dir / "missing" / "out.gif");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::input);
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos);
  }
}

TEST(AtomicFile, OutputEqualToInputIsRefused) {
  test::ScratchDir dir;
  std::ofstream(dir / "in.png") << "x";
  EXPECT_THROW(ensure_not_same_file(dir / "in.png", dir / "in.png"), Error);
  EXPECT_THROW(ensure_not_same_file(dir / "in.png", dir.path() / "." / "in.png"), Error);
  EXPECT_NO_THROW(ensure_not_same_file(dir / "in.png", dir / "out.png"));
}

}  // namespace
}  // namespace charanim
