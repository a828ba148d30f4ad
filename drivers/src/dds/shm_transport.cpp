#include "ahrs/drivers/dds/shm_transport.hpp"

#include <fcntl.h>
#include <linux/futex.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include <fastdds/rtps/transport/TransportInterface.h>
#include <spdlog/spdlog.h>

namespace ahrs::drivers::dds {

namespace rtps = eprosima::fastdds::rtps;
using eprosima::fastrtps::rtps::LocatorSelector;
using eprosima::fastrtps::rtps::LocatorSelectorEntry;
using eprosima::fastrtps::rtps::octet;
using eprosima::fastrtps::rtps::SenderResource;
using Locator = eprosima::fastdds::rtps::Locator;

namespace shm {
namespace {

constexpr std::uint32_t kMagic = 0x41485331;  // "AHS1": this layout
constexpr std::uint32_t kWrap = 0xFFFFFFFFu;  // length word: the rest of the ring is unused
constexpr std::size_t kRecordHeader = 8;      // u32 length, u32 reserved

static_assert(std::atomic<std::uint64_t>::is_always_lock_free);
static_assert(std::atomic<std::uint32_t>::is_always_lock_free);

}  // namespace

// The port file. All zero is an empty port of this layout (magic is set by the first reader).
struct alignas(64) PortHeader {
  std::atomic<std::uint32_t> magic;
  std::atomic<std::uint32_t> closed;            // 1: its reader closed it and removed the file
  alignas(64) std::atomic<std::uint32_t> wake;  // futex word, bumped after every message
  std::atomic<std::uint32_t> sleeping;          // the reader is (about to be) in futex_wait
};
struct alignas(64) LaneHeader {
  alignas(64) std::atomic<std::uint64_t> head;  // bytes ever written (the lane's sender)
  alignas(64) std::atomic<std::uint64_t> tail;  // bytes ever consumed (the port's reader)
};
constexpr std::size_t kRingsOffset = 4096;
static_assert(sizeof(PortHeader) + shm::kLanes * sizeof(LaneHeader) <= kRingsOffset);
constexpr std::size_t kSegmentBytes = kRingsOffset + kLanes * kLaneBytes;

struct Segment {
  PortHeader header;
  LaneHeader lanes[kLanes];

  unsigned char* ring(std::size_t lane) {
    return reinterpret_cast<unsigned char*>(this) + kRingsOffset + lane * kLaneBytes;
  }
};

namespace {

constexpr std::size_t align8(std::size_t n) {
  return (n + 7) & ~std::size_t{7};
}

// Open-file-description record locks on one byte: taken (or tested), never waited for.
struct flock one_byte_write_lock(off_t byte) {
  struct flock fl {};
  fl.l_type = F_WRLCK;
  fl.l_whence = SEEK_SET;
  fl.l_start = byte;
  fl.l_len = 1;
  return fl;
}
enum class Lock { kTaken, kHeld, kUnsupported };
Lock ofd_try_lock(int fd, off_t byte) {
  struct flock fl = one_byte_write_lock(byte);
  if (::fcntl(fd, F_OFD_SETLK, &fl) == 0) return Lock::kTaken;
  return errno == EAGAIN || errno == EACCES ? Lock::kHeld : Lock::kUnsupported;
}
bool ofd_locked_by_other(int fd, off_t byte) {
  struct flock fl = one_byte_write_lock(byte);
  if (::fcntl(fd, F_OFD_GETLK, &fl) != 0) return true;  // cannot tell: assume it is in use
  return fl.l_type != F_UNLCK;
}

Segment* map_segment(int fd) {
  void* p = ::mmap(nullptr, kSegmentBytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  return p == MAP_FAILED ? nullptr : static_cast<Segment*>(p);
}

std::uint32_t read_magic(int fd) {
  std::uint32_t magic = 0;
  if (::pread(fd, &magic, sizeof magic, 0) != static_cast<ssize_t>(sizeof magic)) return 0;
  return magic;
}

long futex(std::atomic<std::uint32_t>* word, int op, std::uint32_t value,
           const struct timespec* timeout) {
  // Not FUTEX_PRIVATE_FLAG: the word is shared between processes.
  return ::syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(word), op, value, timeout, nullptr,
                   0);
}

std::string errno_text() {
  return std::strerror(errno);
}

}  // namespace

std::string port_path(const std::string& directory, std::uint32_t port) {
  return directory + "/ahrs_shm_v1_port" + std::to_string(port);  // v1: this layout
}

Stats& stats() {
  static Stats s;
  return s;
}

// ---------------------------------------------------------------------------------------------
// PortReader

std::unique_ptr<PortReader> PortReader::open(const std::string& directory, std::uint32_t port,
                                             std::string* why) {
  const std::string path = port_path(directory, port);
  for (int attempt = 0; attempt < 4; ++attempt) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) {
      *why = path + ": " + errno_text();
      return nullptr;
    }
    if (const Lock l = ofd_try_lock(fd, 0); l != Lock::kTaken) {
      *why = path + (l == Lock::kHeld ? ": a running reader holds it"
                                      : ": no record locks here: " + errno_text());
      ::close(fd);
      return nullptr;
    }
    // The file we locked must still be the one under that name (its reader may have just
    // closed and removed it).
    struct stat mine {
    }, named{};
    if (::fstat(fd, &mine) != 0 || ::stat(path.c_str(), &named) != 0 ||
        mine.st_ino != named.st_ino || mine.st_dev != named.st_dev) {
      ::close(fd);
      continue;
    }
    bool taken_over = mine.st_size != 0;
    const std::uint32_t magic = read_magic(fd);
    if (mine.st_size != static_cast<off_t>(kSegmentBytes) || (magic != 0 && magic != kMagic)) {
      // Not this layout (another version, or a file cut short): nobody of this version can
      // have it mapped, so it is safe to empty it.
      taken_over = false;
      if (::ftruncate(fd, 0) != 0 || ::ftruncate(fd, static_cast<off_t>(kSegmentBytes)) != 0) {
        *why = path + ": cannot size it: " + errno_text();
        ::close(fd);
        return nullptr;
      }
    }
    Segment* seg = map_segment(fd);
    if (seg == nullptr) {
      *why = path + ": mmap: " + errno_text();
      ::close(fd);
      return nullptr;
    }
    seg->header.magic.store(kMagic);
    seg->header.closed.store(0);
    // What a killed reader left unread was for it, not for us.
    for (auto& lane : seg->lanes) lane.tail.store(lane.head.load());
    if (taken_over) stats().ports_taken_over.fetch_add(1, std::memory_order_relaxed);
    return std::unique_ptr<PortReader>(new PortReader(path, fd, seg));
  }
  *why = path + ": removed and recreated while opening it";
  return nullptr;
}

PortReader::PortReader(std::string path, int fd, Segment* seg)
    : path_(std::move(path)), fd_(fd), seg_(seg) {}

PortReader::~PortReader() {
  // Senders that see `closed` let go of this file and open the name again.
  seg_->header.closed.store(1);
  ::unlink(path_.c_str());
  wake();
  ::munmap(seg_, kSegmentBytes);
  ::close(fd_);  // drops the reader's lock
}

bool PortReader::has_data() const {
  for (const auto& lane : seg_->lanes)
    if (lane.head.load() != lane.tail.load(std::memory_order_relaxed)) return true;
  return false;
}

std::size_t PortReader::poll(const std::function<void(const unsigned char*, std::uint32_t)>& fn) {
  std::size_t delivered = 0;
  for (std::size_t i = 0; i < kLanes; ++i) {
    LaneHeader& lane = seg_->lanes[i];
    unsigned char* ring = seg_->ring(i);
    const std::uint64_t head = lane.head.load(std::memory_order_acquire);
    std::uint64_t tail = lane.tail.load(std::memory_order_relaxed);
    if (head - tail > kLaneBytes) {  // impossible unless a process wrote garbage
      stats().corrupt_lanes.fetch_add(1, std::memory_order_relaxed);
      lane.tail.store(head, std::memory_order_release);
      continue;
    }
    while (tail != head) {
      const std::size_t pos = tail % kLaneBytes;
      std::uint32_t size;
      std::memcpy(&size, ring + pos, sizeof size);
      if (size == kWrap) {
        if (pos == 0 || kLaneBytes - pos >= head - tail) {  // a wrap is followed by a record
          stats().corrupt_lanes.fetch_add(1, std::memory_order_relaxed);
          tail = head;
          break;
        }
        tail += kLaneBytes - pos;
        continue;
      }
      if (size > kMaxMessage || kRecordHeader + size > kLaneBytes - pos ||
          align8(kRecordHeader + size) > head - tail) {
        stats().corrupt_lanes.fetch_add(1, std::memory_order_relaxed);
        tail = head;
        break;
      }
      fn(ring + pos + kRecordHeader, size);
      ++delivered;
      tail += align8(kRecordHeader + size);
      lane.tail.store(tail, std::memory_order_release);  // the sender may reuse it now
    }
    lane.tail.store(tail, std::memory_order_release);
  }
  return delivered;
}

bool PortReader::wait(std::chrono::milliseconds timeout, const std::atomic<bool>& keep_going) {
  PortHeader& h = seg_->header;
  const std::uint32_t seen = h.wake.load();
  h.sleeping.store(1);
  bool timed_out = false;
  // keep_going is read after `seen`: a stop() that clears it then calls wake() either is seen
  // here or changes `wake`, so the futex returns at once.
  if (!has_data() && keep_going.load()) {
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count();
    struct timespec ts {};
    ts.tv_sec = static_cast<time_t>(ns / 1000000000);
    ts.tv_nsec = static_cast<long>(ns % 1000000000);
    // Returns at once if a sender bumped `wake` since `seen`.
    timed_out = futex(&h.wake, FUTEX_WAIT, seen, &ts) != 0 && errno == ETIMEDOUT;
  }
  h.sleeping.store(0);
  return !timed_out;
}

void PortReader::wake() {
  seg_->header.wake.fetch_add(1);
  futex(&seg_->header.wake, FUTEX_WAKE, 1, nullptr);
}

// ---------------------------------------------------------------------------------------------
// PortWriter

std::unique_ptr<PortWriter> PortWriter::open(const std::string& directory, std::uint32_t port,
                                             std::string* why) {
  const std::string path = port_path(directory, port);
  const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) {
    *why = path + ": " + errno_text();
    return nullptr;
  }
  auto fail = [&](const std::string& reason) {
    *why = path + ": " + reason;
    ::close(fd);
    return nullptr;
  };
  struct stat st {};
  if (::fstat(fd, &st) != 0 || st.st_size != static_cast<off_t>(kSegmentBytes) ||
      read_magic(fd) != kMagic)
    return fail("not a port of this version (yet)");
  if (!ofd_locked_by_other(fd, 0)) return fail("no running reader");
  std::size_t lane = kLanes;
  for (std::size_t i = 0; i < kLanes && lane == kLanes; ++i)
    if (ofd_try_lock(fd, static_cast<off_t>(1 + i)) == Lock::kTaken) lane = i;
  if (lane == kLanes)
    return fail("all " + std::to_string(kLanes) + " sender lanes are taken by running processes");
  // The pages this sender will touch, allocated now: on a full /dev/shm that fails here (and the
  // reader is served over UDP) instead of raising SIGBUS in a later push.
  if (::posix_fallocate(fd, 0, static_cast<off_t>(kRingsOffset)) != 0 ||
      ::posix_fallocate(fd, static_cast<off_t>(kRingsOffset + lane * kLaneBytes),
                        static_cast<off_t>(kLaneBytes)) != 0)
    return fail("cannot allocate its lane (is /dev/shm full?)");
  Segment* seg = map_segment(fd);
  if (seg == nullptr) return fail("mmap: " + errno_text());
  if (seg->header.closed.load() != 0) {
    ::munmap(seg, kSegmentBytes);
    return fail("closed by its reader");
  }
  return std::unique_ptr<PortWriter>(new PortWriter(fd, seg, lane));
}

PortWriter::PortWriter(int fd, Segment* seg, std::size_t lane) : fd_(fd), seg_(seg), lane_(lane) {}

PortWriter::~PortWriter() {
  ::munmap(seg_, kSegmentBytes);
  ::close(fd_);  // drops the lane's lock
}

PortWriter::Push PortWriter::push(const void* data, std::uint32_t size) {
  PortHeader& h = seg_->header;
  if (h.closed.load(std::memory_order_relaxed) != 0) return Push::kClosed;
  if (size > kMaxMessage) return Push::kFull;
  LaneHeader& lane = seg_->lanes[lane_];
  unsigned char* ring = seg_->ring(lane_);
  const std::uint64_t head = lane.head.load(std::memory_order_relaxed);  // ours alone
  const std::uint64_t tail = lane.tail.load(std::memory_order_acquire);
  const std::size_t need = align8(kRecordHeader + size);
  std::size_t pos = head % kLaneBytes;
  const std::size_t contiguous = kLaneBytes - pos;
  const std::size_t total = need <= contiguous ? need : contiguous + need;
  if (head - tail > kLaneBytes || head - tail + total > kLaneBytes) {
    stats().dropped_full.fetch_add(1, std::memory_order_relaxed);
    return Push::kFull;
  }
  if (need > contiguous) {
    std::memcpy(ring + pos, &kWrap, sizeof kWrap);
    pos = 0;
  }
  const std::uint32_t reserved = 0;
  std::memcpy(ring + pos, &size, sizeof size);
  std::memcpy(ring + pos + 4, &reserved, sizeof reserved);
  if (size != 0) std::memcpy(ring + pos + kRecordHeader, data, size);  // data may be null then
  // One store publishes the record (and a wrap before it); a sender killed before it published
  // nothing. seq_cst, with `wake` and `sleeping`, so that a reader going to sleep sees it.
  lane.head.store(head + total);
  h.wake.fetch_add(1);
  if (h.sleeping.load() != 0) futex(&h.wake, FUTEX_WAKE, 1, nullptr);
  stats().sent.fetch_add(1, std::memory_order_relaxed);
  return Push::kOk;
}

namespace {

std::mutex reserved_mutex;
std::map<std::pair<std::string, std::uint32_t>, std::unique_ptr<PortReader>> reserved;

}  // namespace

std::uint32_t reserve_port(const std::string& directory, std::string* why) {
  std::lock_guard lock(reserved_mutex);
  for (std::uint32_t port = 1; port <= kMaxPorts; ++port) {
    if (reserved.count({directory, port}) != 0) continue;
    if (auto reader = PortReader::open(directory, port, why)) {
      reserved.emplace(std::make_pair(directory, port), std::move(reader));
      return port;
    }
    // Held by a running reader, or another user's file: try the next. No directory, or no
    // record locks on it: no port will do.
    if (why->find("No such file or directory") != std::string::npos ||
        why->find("no record locks") != std::string::npos)
      return 0;
  }
  *why = directory + ": all " + std::to_string(kMaxPorts) + " shared-memory ports are in use";
  return 0;
}

bool release_port(const std::string& directory, std::uint32_t port) {
  std::lock_guard lock(reserved_mutex);
  return reserved.erase({directory, port}) != 0;
}

// The reservation of `port`, handed to the input channel that opens it (nullptr: none).
std::unique_ptr<PortReader> take_reserved(const std::string& directory, std::uint32_t port) {
  std::lock_guard lock(reserved_mutex);
  auto it = reserved.find({directory, port});
  if (it == reserved.end()) return nullptr;
  auto reader = std::move(it->second);
  reserved.erase(it);
  return reader;
}

}  // namespace shm

// ---------------------------------------------------------------------------------------------
// The Fast DDS transport

namespace {

std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h = 1469598103934665603ull) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

// 0100::/64 (discard-only) + a hash of this boot and this shared-memory directory: peers with the
// same address reach our files.
void host_address(const std::string& directory, octet address[16]) {
  std::string boot_id;
  std::ifstream("/proc/sys/kernel/random/boot_id") >> boot_id;
  struct stat st {};
  ::stat(directory.c_str(), &st);
  const std::uint64_t where[2] = {static_cast<std::uint64_t>(st.st_dev),
                                  static_cast<std::uint64_t>(st.st_ino)};
  const std::uint64_t h = fnv1a(where, sizeof where, fnv1a(boot_id.data(), boot_id.size()));
  std::memset(address, 0, 16);
  address[0] = 0x01;
  std::memcpy(address + 8, &h, 8);
}

Locator make_locator(std::uint32_t port, const octet host[16]) {
  Locator l;
  l.kind = kShmLocatorKind;
  l.port = port;
  std::memcpy(l.address, host, 16);
  return l;
}

// The fill*Locator calls: a port Fast DDS computed, unless the locator names one.
bool fill_port(Locator& l, std::uint32_t port) {
  if (l.port == 0) l.port = port;
  return true;
}

class ShmTransport;

class ShmSender : public SenderResource {
 public:
  explicit ShmSender(ShmTransport& transport);
};

class ShmTransport : public rtps::TransportInterface {
 public:
  explicit ShmTransport(const ShmTransportDescriptor& d)
      : TransportInterface(kShmLocatorKind), descriptor_(d) {
    host_address(descriptor_.directory, host_);
  }
  ~ShmTransport() override { shutdown(); }

  bool init(const eprosima::fastrtps::rtps::PropertyPolicy* = nullptr) override { return true; }

  bool IsInputChannelOpen(const Locator& l) const override {
    std::lock_guard lock(inputs_mutex_);
    return IsLocatorSupported(l) && inputs_.count(l.port) != 0;
  }
  bool IsLocatorSupported(const Locator& l) const override { return l.kind == kShmLocatorKind; }
  bool is_locator_allowed(const Locator& l) const override {
    return IsLocatorSupported(l) && std::memcmp(l.address, host_, 16) == 0;
  }
  Locator RemoteToMainLocal(const Locator&) const override { return locator(0); }
  bool transform_remote_locator(const Locator& remote, Locator& result) const override {
    if (!is_locator_allowed(remote)) return false;
    result = remote;
    return true;
  }

  bool OpenOutputChannel(rtps::SendResourceList& list, const Locator& l) override {
    if (!IsLocatorSupported(l)) return false;
    for (const auto& r : list)
      if (r->kind() == kShmLocatorKind) return true;
    list.emplace_back(std::make_unique<ShmSender>(*this));
    return true;
  }

  bool OpenInputChannel(const Locator& l, rtps::TransportReceiverInterface* receiver,
                        std::uint32_t) override {
    if (!is_locator_allowed(l)) return false;
    std::lock_guard lock(inputs_mutex_);
    if (inputs_.count(l.port) != 0) return true;
    std::string why;
    auto reader = shm::take_reserved(descriptor_.directory, l.port);
    if (!reader) reader = shm::PortReader::open(descriptor_.directory, l.port, &why);
    if (!reader) {
      spdlog::debug("DDS shared memory: port {} not opened: {}", l.port, why);
      return false;  // Fast DDS logs it; writers then find no reader there and use UDP
    }
    auto input = std::make_unique<Input>();
    input->reader = std::move(reader);
    input->thread = std::thread(
        [this, in = input.get(), receiver, local = l] { receive_loop(*in, receiver, local); });
    inputs_.emplace(l.port, std::move(input));
    return true;
  }

  bool CloseInputChannel(const Locator& l) override {
    std::unique_ptr<Input> input;
    {
      std::lock_guard lock(inputs_mutex_);
      auto it = inputs_.find(l.port);
      if (it == inputs_.end()) return false;
      input = std::move(it->second);
      inputs_.erase(it);
    }
    stop(*input);
    return true;
  }

  bool DoInputLocatorsMatch(const Locator& a, const Locator& b) const override {
    return IsLocatorSupported(a) && IsLocatorSupported(b) && a.port == b.port;
  }
  rtps::LocatorList NormalizeLocator(const Locator& l) override {
    rtps::LocatorList list;
    list.push_back(locator(l.port));
    return list;
  }

  // Entries that can be reached through our files are served by them alone: their other
  // (UDP) locators are dropped from the entry, as Fast DDS does for its own shared memory.
  void select_locators(LocatorSelector& selector) const override {
    auto& entries = selector.transport_starts();
    for (std::size_t i = 0; i < entries.size(); ++i) {
      LocatorSelectorEntry* entry = entries[i];
      if (!entry->transport_should_process) continue;
      std::vector<Locator> ours;
      for (const Locator& l : entry->unicast)
        if (is_locator_allowed(l) && const_cast<ShmTransport*>(this)->reachable(l.port))
          ours.push_back(l);
      if (ours.empty()) continue;
      entry->unicast.clear();
      entry->multicast.clear();
      for (const Locator& l : ours) entry->unicast.push_back(l);
      for (std::size_t j = 0; j < entry->unicast.size(); ++j)
        if (!selector.is_selected(entry->unicast[j])) entry->state.unicast.push_back(j);
      selector.select(i);
      std::lock_guard lock(routed_mutex_);
      if (routed_.insert(entry->remote_guid).second)
        shm::stats().readers_routed.fetch_add(1, std::memory_order_relaxed);
    }
  }

  bool is_local_locator(const Locator& l) const override { return is_locator_allowed(l); }
  rtps::TransportDescriptorInterface* get_configuration() override { return &descriptor_; }
  void AddDefaultOutputLocator(rtps::LocatorList&) override {}
  bool getDefaultMetatrafficMulticastLocators(rtps::LocatorList&, std::uint32_t) const override {
    return false;  // no multicast over shared memory: discovery goes by UDP
  }
  // No participant-wide locators (shm::reserve_port says why): readers carry their own.
  bool getDefaultMetatrafficUnicastLocators(rtps::LocatorList&, std::uint32_t) const override {
    return false;
  }
  bool getDefaultUnicastLocators(rtps::LocatorList&, std::uint32_t) const override { return false; }
  bool fillMetatrafficMulticastLocator(Locator& l, std::uint32_t port) const override {
    return fill_port(l, port);
  }
  bool fillMetatrafficUnicastLocator(Locator& l, std::uint32_t port) const override {
    return fill_port(l, port);
  }
  bool configureInitialPeerLocator(Locator& l,
                                   const eprosima::fastrtps::rtps::PortParameters& params,
                                   std::uint32_t domain, rtps::LocatorList& list) const override {
    if (l.port != 0) {
      list.push_back(l);
      return true;
    }
    for (std::uint32_t id = 0; id < descriptor_.maxInitialPeersRange; ++id) {
      Locator peer = l;
      peer.port = params.getUnicastPort(domain, id);
      list.push_back(peer);
    }
    return true;
  }
  bool fillUnicastLocator(Locator& l, std::uint32_t port) const override {
    return fill_port(l, port);
  }
  std::uint32_t max_recv_buffer_size() const override { return shm::kMaxMessage; }

  void shutdown() override {
    std::map<std::uint32_t, std::unique_ptr<Input>> inputs;
    {
      std::lock_guard lock(inputs_mutex_);
      inputs.swap(inputs_);
    }
    for (auto& [port, input] : inputs) stop(*input);
    std::lock_guard lock(send_mutex_);
    writers_.clear();
  }

  // Called by ShmSender for every message Fast DDS sends through this transport.
  bool send(const octet* data, std::uint32_t size,
            eprosima::fastrtps::rtps::LocatorsIterator* begin,
            eprosima::fastrtps::rtps::LocatorsIterator* end) {
    std::lock_guard lock(send_mutex_);
    for (; *begin != *end; ++(*begin)) {
      const Locator& l = **begin;
      if (!is_locator_allowed(l)) continue;
      for (int attempt = 0; attempt < 2; ++attempt) {
        shm::PortWriter* w = writer_locked(l.port);
        if (w == nullptr) break;
        if (w->push(data, size) != shm::PortWriter::Push::kClosed) break;
        writers_.erase(l.port);  // its reader went away cleanly: a new one may be there
      }
    }
    return true;  // a dropped message is a lost datagram; reliable writers resend it
  }

 private:
  struct Input {
    std::unique_ptr<shm::PortReader> reader;
    std::thread thread;
    std::atomic<bool> running{true};
  };

  Locator locator(std::uint32_t port) const { return make_locator(port, host_); }

  void receive_loop(Input& in, rtps::TransportReceiverInterface* receiver, Locator local) {
    const Locator remote = locator(0);
    while (in.running.load()) {
      const std::size_t n = in.reader->poll([&](const unsigned char* data, std::uint32_t size) {
        receiver->OnDataReceived(data, size, local, remote);
      });
      if (n == 0) in.reader->wait(std::chrono::milliseconds(200), in.running);
    }
  }

  void stop(Input& in) {
    in.running.store(false);
    in.reader->wake();
    if (in.thread.joinable()) in.thread.join();
    in.reader.reset();
  }

  bool reachable(std::uint32_t port) {
    std::lock_guard lock(send_mutex_);
    return writer_locked(port) != nullptr;
  }

  // The writer for `port`, opened on first use; a port that cannot be opened is tried again
  // at most every 100 ms (send runs on the writers' threads: no file system call per sample).
  shm::PortWriter* writer_locked(std::uint32_t port) {
    auto it = writers_.find(port);
    const auto now = std::chrono::steady_clock::now();
    if (it != writers_.end()) {
      if (it->second.writer) return it->second.writer.get();
      if (now < it->second.retry_at) {
        shm::stats().dropped_no_port.fetch_add(1, std::memory_order_relaxed);
        return nullptr;
      }
    }
    std::string why;
    auto writer = shm::PortWriter::open(descriptor_.directory, port, &why);
    auto& slot = writers_[port];
    slot.retry_at = now + std::chrono::milliseconds(100);
    if (!writer) {
      if (!slot.warned && why.find("lanes are taken") != std::string::npos) {
        spdlog::warn("DDS shared memory: {}; that reader gets nothing over shared memory", why);
        slot.warned = true;
      }
      shm::stats().dropped_no_port.fetch_add(1, std::memory_order_relaxed);
      slot.writer.reset();
      return nullptr;
    }
    slot.writer = std::move(writer);
    return slot.writer.get();
  }

  struct WriterSlot {
    std::unique_ptr<shm::PortWriter> writer;
    std::chrono::steady_clock::time_point retry_at{};
    bool warned = false;
  };

  ShmTransportDescriptor descriptor_;
  octet host_[16]{};
  mutable std::mutex inputs_mutex_;
  std::map<std::uint32_t, std::unique_ptr<Input>> inputs_;
  std::mutex send_mutex_;
  std::map<std::uint32_t, WriterSlot> writers_;
  mutable std::mutex routed_mutex_;
  mutable std::set<eprosima::fastrtps::rtps::GUID_t> routed_;  // readers served by shared memory
};

ShmSender::ShmSender(ShmTransport& transport) : SenderResource(kShmLocatorKind) {
  send_lambda_ = [&transport](const octet* data, std::uint32_t size,
                              eprosima::fastrtps::rtps::LocatorsIterator* begin,
                              eprosima::fastrtps::rtps::LocatorsIterator* end,
                              const std::chrono::steady_clock::time_point&) {
    return transport.send(data, size, begin, end);
  };
  clean_up = [] {};
}

}  // namespace

Locator shm::locator(const std::string& directory, std::uint32_t port) {
  octet host[16];
  host_address(directory, host);
  return make_locator(port, host);
}

ShmTransportDescriptor::ShmTransportDescriptor()
    : TransportDescriptorInterface(shm::kMaxMessage, rtps::s_maximumInitialPeersRange) {}

rtps::TransportInterface* ShmTransportDescriptor::create_transport() const {
  return new ShmTransport(*this);
}

}  // namespace ahrs::drivers::dds
