// McapWriter on a disk that fails: a file-size limit (RLIMIT_FSIZE, as `ulimit -f` sets) in a
// child process, a full device, a path it cannot create. The writer never throws after it
// opened, never leaves half a record, counts what is in no file, and what it wrote reads back.

#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "common/mcap/mcap_reader.h"
#include "common/mcap/mcap_writer.h"

namespace stewart::mcap {
namespace {

struct ChildResult {
  bool ok_after_close = true;
  std::uint64_t in_file = 0, unwritten = 0, given = 0;
  bool error_named_the_file = false;
};

// In a child with the file-size limit `limit_bytes` (SIGXFSZ ignored: writes fail with EFBIG,
// as in the recorder): writes `n` messages of random sizes, flushing now and then, and closes.
ChildResult WriteUnderLimit(const std::string& path, std::uint64_t limit_bytes, int n,
                            unsigned seed) {
  int fds[2];
  if (pipe(fds) != 0) ADD_FAILURE() << "pipe";
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    signal(SIGXFSZ, SIG_IGN);
    rlimit lim{static_cast<rlim_t>(limit_bytes), static_cast<rlim_t>(limit_bytes)};
    setrlimit(RLIMIT_FSIZE, &lim);
    ChildResult r;
    {
      McapWriter w(path, "", "test", /*chunk_size=*/4096);
      const auto schema = w.AddSchema("test.Msg", "protobuf", "descriptor");
      const auto a = w.AddChannel(schema, "topic_a", "protobuf", {{"k", "v"}});
      const auto b = w.AddChannel(schema, "topic_b", "protobuf", {});
      w.WriteMetadata("run", {{"config_toml", "[plant]\n"}});
      std::mt19937 rng(seed);
      for (int i = 0; i < n; ++i) {
        const std::string data(rng() % 300, static_cast<char>('a' + i % 26));
        w.WriteMessage(i % 3 == 0 ? b : a, static_cast<uint32_t>(i), 1000 + i, 900 + i, data);
        ++r.given;
        if (rng() % 50 == 0) w.Flush();
      }
      r.ok_after_close = w.Close();
      r.in_file = w.message_count();
      r.unwritten = w.messages_unwritten();
      r.error_named_the_file = w.ok() || (w.error().find(path) == 0 &&
                                          w.error().find("File too large") != std::string::npos);
    }
    if (write(fds[1], &r, sizeof r) != static_cast<ssize_t>(sizeof r)) _exit(3);
    _exit(0);
  }
  close(fds[1]);
  ChildResult r;
  const bool got = read(fds[0], &r, sizeof r) == static_cast<ssize_t>(sizeof r);
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_TRUE(got && WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "the child ended by " << (WIFSIGNALED(status) ? WTERMSIG(status) : -1);
  return r;
}

// Random limits: what the writer says is in the file is exactly what a reader finds there, a
// prefix of what it was given (nothing missing in the middle), the file is within the limit and
// never corrupt; the rest is counted as unwritten.
TEST(McapWriterDiskTest, AFileSizeLimitEndsWritingCleanlyAndEverythingWrittenReadsBack) {
  std::mt19937 rng(17);
  int failed = 0, ended_properly = 0;
  for (int trial = 0; trial < 24; ++trial) {
    const std::uint64_t limit = 300 + rng() % 60000;
    const std::string path = std::string(::testing::TempDir()) + "/limited.mcap";
    const ChildResult r = WriteUnderLimit(path, limit, 1500, static_cast<unsigned>(trial));
    struct stat st {};
    ASSERT_EQ(stat(path.c_str(), &st), 0);
    EXPECT_LE(static_cast<std::uint64_t>(st.st_size), limit) << trial;
    EXPECT_EQ(r.in_file + r.unwritten, r.given) << trial;
    EXPECT_TRUE(r.error_named_the_file) << trial;
    std::uint32_t next = 0;
    bool in_order = true;
    const ReadResult read = ReadMcapFile(path, [&](const Channel&, const Message& m) {
      in_order = in_order && m.sequence == next;
      ++next;
    });
    ASSERT_TRUE(read.ok) << trial << ": " << read.error;
    EXPECT_TRUE(in_order) << trial;
    EXPECT_EQ(read.message_count, r.in_file) << trial << " limit " << limit;
    failed += r.unwritten > 0;
    ended_properly += read.complete;
    if (r.unwritten == 0) {
      EXPECT_TRUE(r.ok_after_close) << trial;
      EXPECT_TRUE(read.complete) << trial;
    } else {
      EXPECT_FALSE(r.ok_after_close) << trial;
    }
    if (read.complete && read.has_statistics) {  // the summary fitted: it counts what is there
      EXPECT_EQ(read.statistics.message_count, r.in_file) << trial;
    }
  }
  // ~225 kB of messages against limits under 60 kB: every trial ran out of room, and most
  // files still ended with a Footer.
  EXPECT_EQ(failed, 24);
  EXPECT_GT(ended_properly, 12);
}

// A limit with room for the data but not the whole summary: the file still ends with DataEnd,
// a Footer and the magic (complete, scanned without a summary).
TEST(McapWriterDiskTest, WithoutRoomForTheSummaryTheFileStillEndsProperly) {
  const std::string path = std::string(::testing::TempDir()) + "/no_summary.mcap";
  int complete = 0, tried = 0, bare_footer = 0;
  for (std::uint64_t limit = 20000; limit < 25000; limit += 37) {  // a chunk's span
    const ChildResult r = WriteUnderLimit(path, limit, 1500, 3);
    const ReadResult read = ReadMcapFile(path);
    ASSERT_TRUE(read.ok) << limit << ": " << read.error;
    ++tried;
    if (read.complete) ++complete;
    if (read.complete && !read.has_statistics) ++bare_footer;
    EXPECT_EQ(read.message_count, r.in_file);
  }
  // A failed chunk gives its bytes back, so most limits leave room for the 50-byte ending.
  EXPECT_GT(complete, tried / 2);
  EXPECT_GT(bare_footer, 0) << "no limit took the DataEnd + Footer ending";
}

TEST(McapWriterDiskTest, AFullDeviceOrAnUncreatablePathIsAClearError) {
  try {
    McapWriter w("/dev/full", "", "test");
    ADD_FAILURE() << "no error on /dev/full";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/full"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No space left on device"), std::string::npos) << e.what();
  }
  try {
    McapWriter w("/nonexistent-dir/run.mcap", "", "test");
    ADD_FAILURE() << "no error for a missing directory";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/run.mcap"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("No such file or directory"), std::string::npos);
  }
}

}  // namespace
}  // namespace stewart::mcap
