// FolderHandle: a folder read as one whole while another is swapped in under its name.
#include "common/folder_handle.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <stdio.h>
#include <sys/file.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "common/error.h"
#include "tests/test_util.h"

namespace amrcast {
namespace {

namespace fs = std::filesystem;

void put(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}
std::string get(const std::string& path) {
  std::ifstream in(path);
  std::string s;
  std::getline(in, s);
  return s;
}

TEST(FolderHandle, ReadsTheFolderItOpenedAfterAnotherIsSwappedInUnderItsName) {
  const std::string dir = test::scratchDir("handle");
  fs::create_directory(dir + "/ds");
  put(dir + "/ds/x", "old");
  const FolderHandle held(dir + "/ds");
  fs::create_directory(dir + "/new");
  put(dir + "/new/x", "new");
  ASSERT_EQ(
      renameat2(AT_FDCWD, (dir + "/new").c_str(), AT_FDCWD, (dir + "/ds").c_str(), RENAME_EXCHANGE),
      0);
  EXPECT_EQ(get(held.path() + "/x"), "old");
  EXPECT_EQ(get(dir + "/ds/x"), "new");
  EXPECT_EQ(held.folder(), dir + "/ds");
  // Held: not removed. Released: removed.
  EXPECT_FALSE(removeUnlessRead(dir + "/new"));
  EXPECT_EQ(get(dir + "/new/x"), "old");
  {
    const FolderHandle second(dir + "/new");  // shared: two readers at once
    EXPECT_EQ(get(second.path() + "/x"), "old");
  }
}

TEST(FolderHandle, AFolderNoOneReadsIsRemoved) {
  const std::string dir = test::scratchDir("handle-free");
  fs::create_directories(dir + "/ds/sub");
  put(dir + "/ds/sub/x", "x");
  { const FolderHandle was(dir + "/ds"); }
  EXPECT_TRUE(removeUnlessRead(dir + "/ds"));
  EXPECT_FALSE(fs::exists(dir + "/ds"));
  EXPECT_TRUE(removeUnlessRead(dir + "/ds"));  // already gone
  EXPECT_THROW({ const FolderHandle h(dir + "/ds"); }, Error);
}

// Opened while a conversion removes the folder (holding it exclusively): once that is done the
// handle finds the folder deleted and opens the one now under the name.
TEST(FolderHandle, OpensTheNewFolderWhenTheOneItFoundWasRemovedMeanwhile) {
  const std::string dir = test::scratchDir("handle-race");
  fs::create_directory(dir + "/ds");
  put(dir + "/ds/x", "old");
  const int remover = ::open((dir + "/ds").c_str(), O_RDONLY | O_DIRECTORY);
  ASSERT_GE(remover, 0);
  ASSERT_EQ(::flock(remover, LOCK_EX), 0);
  std::string seen;
  std::thread reader([&] {
    const FolderHandle h(dir + "/ds");  // opens the old folder, then waits for the lock
    seen = get(h.path() + "/x");
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  fs::rename(dir + "/ds", dir + "/gone");
  fs::create_directory(dir + "/ds");
  put(dir + "/ds/x", "new");
  fs::remove_all(dir + "/gone");
  ::close(remover);
  reader.join();
  EXPECT_EQ(seen, "new");
}

TEST(FolderHandle, MessagesNameTheFolderAsTheUserNamedIt) {
  const std::string dir = test::scratchDir("handle-names");
  fs::create_directory(dir + "/ds");
  const FolderHandle held(dir + "/ds");
  const std::string p = held.path();
  EXPECT_EQ(showUserPaths(p + "/dens.q8: bad magic; and " + p),
            dir + "/ds/dens.q8: bad magic; and " + dir + "/ds");
  // Another descriptor whose number starts with this one's is not this folder.
  EXPECT_EQ(showUserPaths(p + "7/x"), p + "7/x");
}

}  // namespace
}  // namespace amrcast
