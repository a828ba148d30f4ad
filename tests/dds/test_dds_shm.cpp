// The shared-memory transport's ports (drivers/include/ahrs/drivers/dds/shm_transport.hpp), with
// real files, real processes killed with SIGKILL and real threads.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <thread>
#include <vector>

#include "ahrs/drivers/dds/shm_transport.hpp"
#include "test_support.hpp"

namespace ahrs::drivers::dds::shm {
namespace {

using test::TempDir;
using Clock = std::chrono::steady_clock;

// A process that runs `body` (which opens a port end and keeps it) then waits to be killed.
class Holder {
 public:
  template <class F>
  explicit Holder(F body) {
    int fds[2];
    EXPECT_EQ(::pipe(fds), 0);
    pid_ = ::fork();
    if (pid_ == 0) {
      ::close(fds[0]);
      const char ok = body() ? '1' : '0';
      (void)!::write(fds[1], &ok, 1);
      for (;;) ::pause();
    }
    ::close(fds[1]);
    char ok = '0';
    pollfd p{fds[0], POLLIN, 0};
    if (::poll(&p, 1, 10000) == 1) {
      EXPECT_EQ(::read(fds[0], &ok, 1), 1);
    }
    ::close(fds[0]);
    ready_ = ok == '1';
  }
  ~Holder() { kill(); }
  bool ready() const { return ready_; }
  void kill() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }

 private:
  pid_t pid_ = -1;
  bool ready_ = false;
};

std::vector<unsigned char> message(std::uint32_t n, std::uint32_t seed) {
  std::vector<unsigned char> m(n);
  for (std::uint32_t i = 0; i < n; ++i) m[i] = static_cast<unsigned char>(seed * 131 + i * 7);
  return m;
}

std::vector<std::vector<unsigned char>> drain(PortReader& r) {
  std::vector<std::vector<unsigned char>> got;
  r.poll([&](const unsigned char* d, std::uint32_t n) { got.emplace_back(d, d + n); });
  return got;
}

constexpr std::uint32_t kPort = 9411;

// A port with its reader and one writer, in a temporary folder.
class DdsShmPair : public ::testing::Test {
 protected:
  void SetUp() override {
    reader = PortReader::open(dir.path(), kPort, &why);
    ASSERT_TRUE(reader) << why;
    writer = PortWriter::open(dir.path(), kPort, &why);
    ASSERT_TRUE(writer) << why;
  }
  TempDir dir;
  std::string why;
  std::unique_ptr<PortReader> reader;
  std::unique_ptr<PortWriter> writer;
};

TEST_F(DdsShmPair, MessagesOfEverySizeArriveIntactInOrderAcrossManyWraps) {
  EXPECT_EQ(writer->lane(), 0u);
  // Sizes from 0 to the largest RTPS message; 8 MB in all, 8 times round the 1 MB lane.
  const std::uint32_t sizes[] = {0, 1, 7, 8, 9, 100, 333, 4096, 65500, 65493, 12345};
  std::uint64_t pushed = 0, bytes = 0;
  std::uint32_t next_check = 0;
  while (bytes < 8 * kLaneBytes) {
    const std::uint32_t n = sizes[pushed % std::size(sizes)];
    const auto m = message(n, static_cast<std::uint32_t>(pushed));
    ASSERT_EQ(writer->push(m.data(), n), PortWriter::Push::kOk) << pushed;
    ++pushed;
    bytes += n;
    if (pushed % 5 == 0) {
      for (const auto& got : drain(*reader)) {
        const std::uint32_t want = sizes[next_check % std::size(sizes)];
        ASSERT_EQ(got, message(want, next_check)) << next_check;
        ++next_check;
      }
    }
  }
  for (const auto& got : drain(*reader)) {
    ASSERT_EQ(got, message(sizes[next_check % std::size(sizes)], next_check));
    ++next_check;
  }
  EXPECT_EQ(next_check, pushed);
  // Too large for any RTPS message: refused, not written.
  std::vector<unsigned char> huge(kMaxMessage + 1);
  EXPECT_EQ(writer->push(huge.data(), kMaxMessage + 1), PortWriter::Push::kFull);
}

TEST_F(DdsShmPair, AFullLaneDropsAtOnceAndTakesMessagesAgainOnceRead) {
  const auto m = message(1000, 1);
  int accepted = 0;
  while (writer->push(m.data(), 1000) == PortWriter::Push::kOk) ++accepted;
  // 1008 bytes a record: every one that fits, and not one more.
  EXPECT_EQ(accepted, static_cast<int>(kLaneBytes / 1008));
  EXPECT_EQ(writer->push(m.data(), 1000), PortWriter::Push::kFull);
  EXPECT_EQ(drain(*reader).size(), static_cast<std::size_t>(accepted));
  EXPECT_EQ(writer->push(m.data(), 1000), PortWriter::Push::kOk);
  EXPECT_EQ(drain(*reader).size(), 1u);
}

// What Fast DDS 2.9.1's shared memory got wrong: a reader killed (at any moment: there is no
// lock it could die holding) neither blocks its writers nor leaves a port nobody can use. The
// next reader takes the port over in place, so a writer that mapped it still reaches it.
TEST(DdsShm, KilledReaderBlocksNoWriterAndItsPortIsTakenOverInPlace) {
  TempDir dir;
  std::string why;
  Holder dead([&] {
    std::string w;
    static std::unique_ptr<PortReader> r;
    r = PortReader::open(dir.path(), kPort, &w);
    return r != nullptr;
  });
  ASSERT_TRUE(dead.ready());
  EXPECT_FALSE(PortReader::open(dir.path(), kPort, &why));
  EXPECT_EQ(why, port_path(dir.path(), kPort) + ": a running reader holds it");
  auto writer = PortWriter::open(dir.path(), kPort, &why);
  ASSERT_TRUE(writer) << why;
  const auto m = message(500, 2);
  ASSERT_EQ(writer->push(m.data(), 500), PortWriter::Push::kOk);
  dead.kill();
  EXPECT_TRUE(std::filesystem::exists(port_path(dir.path(), kPort)));  // left behind
  EXPECT_FALSE(PortWriter::open(dir.path(), kPort, &why));
  EXPECT_EQ(why, port_path(dir.path(), kPort) + ": no running reader");
  // Writing on into the dead port: every push returns at once, dropping once the lane is full.
  double longest_s = 0;
  int full = 0;
  for (int i = 0; i < 5000; ++i) {
    const auto t0 = Clock::now();
    full += writer->push(m.data(), 500) == PortWriter::Push::kFull;
    longest_s = std::max(longest_s, std::chrono::duration<double>(Clock::now() - t0).count());
  }
  EXPECT_GT(full, 2000);
  EXPECT_LT(longest_s, 0.1) << "a push waited for the dead reader";
  const auto taken_before = stats().ports_taken_over.load();
  auto reader = PortReader::open(dir.path(), kPort, &why);
  ASSERT_TRUE(reader) << why;
  EXPECT_EQ(stats().ports_taken_over.load(), taken_before + 1);
  EXPECT_TRUE(drain(*reader).empty());  // what the dead reader had not read is dropped
  const auto fresh = message(300, 3);
  ASSERT_EQ(writer->push(fresh.data(), 300), PortWriter::Push::kOk);  // the old mapping
  const auto got = drain(*reader);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], fresh);
}

TEST(DdsShm, KilledWriterGivesItsLaneToTheNextAndLiveLanesAreNeverShared) {
  TempDir dir;
  std::string why;
  auto reader = PortReader::open(dir.path(), kPort, &why);
  ASSERT_TRUE(reader) << why;
  {
    Holder dead([&] {
      std::string w;
      static std::unique_ptr<PortWriter> wr;
      wr = PortWriter::open(dir.path(), kPort, &w);
      const auto m = message(64, 9);
      return wr && wr->lane() == 0 && wr->push(m.data(), 64) == PortWriter::Push::kOk;
    });
    ASSERT_TRUE(dead.ready());
    auto second = PortWriter::open(dir.path(), kPort, &why);
    ASSERT_TRUE(second) << why;
    EXPECT_EQ(second->lane(), 1u);  // lane 0 is the live child's
    dead.kill();
  }
  const auto got = drain(*reader);  // the dead writer's complete message is still delivered
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], message(64, 9));
  auto next = PortWriter::open(dir.path(), kPort, &why);
  ASSERT_TRUE(next) << why;
  EXPECT_EQ(next->lane(), 0u);
  const auto m = message(77, 4);
  ASSERT_EQ(next->push(m.data(), 77), PortWriter::Push::kOk);
  EXPECT_EQ(drain(*reader), std::vector<std::vector<unsigned char>>{m});
  // Every lane held: the next writer is refused, with the reason.
  std::vector<std::unique_ptr<PortWriter>> all;
  for (std::size_t i = 1; i < kLanes; ++i) {
    all.push_back(PortWriter::open(dir.path(), kPort, &why));
    ASSERT_TRUE(all.back()) << why;
  }
  EXPECT_FALSE(PortWriter::open(dir.path(), kPort, &why));
  EXPECT_EQ(why, port_path(dir.path(), kPort) + ": all 16 sender lanes are taken by running " +
                     "processes");
}

TEST_F(DdsShmPair, ClosedPortIsRemovedAndItsWritersToldSoTheyReopen) {
  reader.reset();
  EXPECT_FALSE(std::filesystem::exists(port_path(dir.path(), kPort)));
  const auto m = message(10, 5);
  EXPECT_EQ(writer->push(m.data(), 10), PortWriter::Push::kClosed);
  EXPECT_FALSE(PortWriter::open(dir.path(), kPort, &why));
  EXPECT_EQ(why, port_path(dir.path(), kPort) + ": No such file or directory");
  reader = PortReader::open(dir.path(), kPort, &why);
  ASSERT_TRUE(reader) << why;
  writer = PortWriter::open(dir.path(), kPort, &why);
  ASSERT_TRUE(writer) << why;
  ASSERT_EQ(writer->push(m.data(), 10), PortWriter::Push::kOk);
  EXPECT_EQ(drain(*reader).size(), 1u);
}

TEST(DdsShm, ForeignOrShortFileUnderThePortNameIsRebuilt) {
  TempDir dir;
  std::string why;
  test::write_file(port_path(dir.path(), kPort), "not a port");
  EXPECT_FALSE(PortWriter::open(dir.path(), kPort, &why));
  EXPECT_EQ(why, port_path(dir.path(), kPort) + ": not a port of this version (yet)");
  auto reader = PortReader::open(dir.path(), kPort, &why);
  ASSERT_TRUE(reader) << why;
  EXPECT_EQ(std::filesystem::file_size(port_path(dir.path(), kPort)), 4096 + kLanes * kLaneBytes);
  auto writer = PortWriter::open(dir.path(), kPort, &why);
  ASSERT_TRUE(writer) << why;
  EXPECT_EQ(PortReader::open(dir.path() / "missing", kPort, &why), nullptr);
  EXPECT_EQ(why, port_path(dir.path() / "missing", kPort) + ": No such file or directory");
}

// Two writer threads and a reader thread that sleeps in wait() between messages: every message
// arrives, in order per writer, and the reader is woken for each (no 200 ms timeouts needed).
TEST(DdsShm, SleepingReaderIsWokenForEveryMessageOfConcurrentWriters) {
  TempDir dir;
  std::string why;
  auto reader = PortReader::open(dir.path(), kPort, &why);
  ASSERT_TRUE(reader) << why;
  constexpr std::uint32_t kEach = 20000;
  std::vector<std::uint32_t> next(2, 0);
  std::atomic<bool> bad{false};
  int timeouts = 0;
  const std::atomic<bool> keep_going{true};
  std::thread rx([&] {
    const auto deadline = Clock::now() + std::chrono::seconds(60);
    while ((next[0] < kEach || next[1] < kEach) && Clock::now() < deadline) {
      const auto n = reader->poll([&](const unsigned char* d, std::uint32_t size) {
        std::uint32_t w, seq;
        std::memcpy(&w, d, 4);
        std::memcpy(&seq, d + 4, 4);
        if (size != 64 || w > 1 || seq != next[w]) bad = true;
        if (w <= 1) next[w] = seq + 1;
      });
      if (n == 0 && !reader->wait(std::chrono::seconds(5), keep_going)) ++timeouts;
    }
  });
  std::vector<std::thread> tx;
  for (std::uint32_t w = 0; w < 2; ++w) {
    tx.emplace_back([&, w] {
      std::string e;
      auto writer = PortWriter::open(dir.path(), kPort, &e);
      if (!writer) return;
      unsigned char m[64] = {};
      for (std::uint32_t seq = 0; seq < kEach; ++seq) {
        std::memcpy(m, &w, 4);
        std::memcpy(m + 4, &seq, 4);
        while (writer->push(m, 64) == PortWriter::Push::kFull) std::this_thread::yield();
        if (seq % 64 == 0) std::this_thread::sleep_for(std::chrono::microseconds(50));
      }
    });
  }
  for (auto& t : tx) t.join();
  const auto t0 = Clock::now();
  rx.join();
  EXPECT_FALSE(bad);
  EXPECT_EQ(next[0], kEach);
  EXPECT_EQ(next[1], kEach);
  // Every message woke the reader: it never sat out a 5 s wait.
  EXPECT_EQ(timeouts, 0);
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 2.0);
  // A reader told to stop does not sleep at all.
  const std::atomic<bool> stop{false};
  const auto t1 = Clock::now();
  EXPECT_TRUE(reader->wait(std::chrono::seconds(5), stop));
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t1).count(), 1.0);
}

// A reader's port: the lowest number no running reader holds, a killed reader's taken over;
// handed to the transport when it opens that port, or given back.
TEST(DdsShm, ReadersReserveTheLowestPortNoRunningReaderHolds) {
  TempDir dir;
  std::string why;
  auto one = PortReader::open(dir.path(), 1, &why);
  ASSERT_TRUE(one) << why;
  Holder dead([&] {
    std::string w;
    static std::unique_ptr<PortReader> r;
    r = PortReader::open(dir.path(), 2, &w);
    return r != nullptr;
  });
  ASSERT_TRUE(dead.ready());
  EXPECT_EQ(reserve_port(dir.path(), &why), 3u) << why;  // 1 ours, 2 the child's
  dead.kill();
  EXPECT_EQ(reserve_port(dir.path(), &why), 2u) << why;  // the killed one's
  EXPECT_EQ(reserve_port(dir.path(), &why), 4u) << why;
  EXPECT_TRUE(release_port(dir.path(), 4));
  EXPECT_FALSE(release_port(dir.path(), 4));
  EXPECT_EQ(reserve_port(dir.path(), &why), 4u) << why;
  for (std::uint32_t p : {2u, 3u, 4u}) EXPECT_TRUE(release_port(dir.path(), p));
  EXPECT_EQ(reserve_port(dir.path() / "missing", &why), 0u);
  EXPECT_EQ(why, port_path(dir.path() / "missing", 1) + ": No such file or directory");
  // The locator names the port and this host's files, in the IPv6 discard prefix.
  const auto l = locator(dir.path(), 7);
  EXPECT_EQ(l.kind, kShmLocatorKind);
  EXPECT_EQ(l.port, 7u);
  EXPECT_EQ(l.address[0], 0x01);
  for (int i = 1; i < 8; ++i) EXPECT_EQ(l.address[i], 0) << i;
  EXPECT_EQ(locator(dir.path(), 9).address[15], l.address[15]);
}

}  // namespace
}  // namespace ahrs::drivers::dds::shm
