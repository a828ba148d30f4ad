#pragma once
// The project's own shared-memory transport for Fast DDS (docs/dds.md, "Shared memory").
//
// Why not Fast DDS 2.9.1's: its ports are guarded by a process-shared mutex that is not robust.
// A subscriber killed while it holds its port's mutex makes every writer that sends to it wait
// out a compiled-in 1 s lock timeout, twice, inside DataWriter::write: 2 s without delivery to
// anyone. Here nothing is ever locked across processes:
//
// - One file per receiving port, /dev/shm/ahrs_shm_v1_port<N>, sized once and never shrunk.
//   Every byte zero is a valid empty port, so no process has to initialise it under a lock.
// - The port has kLanes single-producer / single-consumer byte rings: one per sending
//   participant. A sender only moves its lane's head, the reader only its tail, both atomics.
//   A full lane drops the message (as a UDP socket would; reliable DDS resends it): a sender
//   never waits for a reader.
// - Who owns what is held in open-file-description (OFD) record locks on the port file: byte 0
//   for the reader, byte 1+i for the sender of lane i. Only ever tried (F_OFD_SETLK, never
//   waited for); the kernel drops them when their process dies, however it dies. A killed
//   reader's port is taken over by the next reader of that port number, in place, so senders
//   that mapped it keep delivering; a killed sender's lane goes to the next sender.
// - The reader sleeps on a futex word in the port (with a timeout); senders wake it.
//
// Locators: Fast DDS 2.9.1 as Debian builds it (with assertions) aborts on a listening locator
// of any kind it does not know, so ours are of kind UDPv6 with an address in the IPv6 discard
// prefix 0100::/64 (RFC 6666) whose low 64 bits name this boot and this /dev/shm. Our
// participants register no real UDPv6 transport; a peer with one that sends there reaches
// nothing and loses nothing (it also has the reader's UDPv4 locators). Peers without this
// transport (other DDS stacks, ROS 2 nodes) use UDPv4.
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include <fastdds/rtps/common/Locator.h>
#include <fastdds/rtps/transport/TransportDescriptorInterface.h>

namespace ahrs::drivers::dds {

inline constexpr std::int32_t kShmLocatorKind = 2;  // LOCATOR_KIND_UDPv6, see above

inline constexpr const char* kShmDirectory = "/dev/shm";

struct ShmTransportDescriptor : eprosima::fastdds::rtps::TransportDescriptorInterface {
  ShmTransportDescriptor();
  eprosima::fastdds::rtps::TransportInterface* create_transport() const override;
  std::uint32_t min_send_buffer_size() const override { return maxMessageSize; }
  std::string directory = kShmDirectory;  // where the port files live (tests use their own)
};

namespace shm {

inline constexpr std::size_t kLanes = 16;
inline constexpr std::size_t kLaneBytes = std::size_t{1} << 20;
inline constexpr std::uint32_t kMaxMessage = 65500;

std::string port_path(const std::string& directory, std::uint32_t port);

// These locators are set on each DataReader (Participant::create_reader), not participant-wide:
// a participant's default locators are sent UDP traffic by every writer that knows them, and
// the writers' own listening locators must stay UDP so that Fast DDS's external-locator filter
// keeps ours in a reader's list. A reader's port is reserved here first: the lowest number in
// 1..kMaxPorts that no running reader holds (a killed reader's is taken over). The transport's
// input channel for that port adopts the reservation.
inline constexpr std::uint32_t kMaxPorts = 4096;
std::uint32_t reserve_port(const std::string& directory, std::string* why);  // 0: none
// Gives back a port that is still only reserved; true if it was.
bool release_port(const std::string& directory, std::uint32_t port);
eprosima::fastdds::rtps::Locator locator(const std::string& directory, std::uint32_t port);

// Counters of one process (every transport instance), for tests and diagnostics.
struct Stats {
  std::atomic<std::uint64_t> sent{0};
  std::atomic<std::uint64_t> dropped_full{0};      // the receiver's lane was full
  std::atomic<std::uint64_t> dropped_no_port{0};   // no live reader / no free lane
  std::atomic<std::uint64_t> ports_taken_over{0};  // readers that reopened a killed reader's port
  std::atomic<std::uint64_t> corrupt_lanes{0};     // lanes reset because of an impossible length
  std::atomic<std::uint64_t> readers_routed{0};  // remote readers a writer serves by shared memory
};
Stats& stats();

struct Segment;

// The receiving end of one port. Holds the port while it lives; on destruction marks it closed
// (so senders let go of their mapping) and removes the file.
class PortReader {
 public:
  // Creates the port or takes over a dead reader's. nullptr (reason in *why) if a live reader
  // holds it or the file cannot be made.
  static std::unique_ptr<PortReader> open(const std::string& directory, std::uint32_t port,
                                          std::string* why);
  ~PortReader();
  PortReader(const PortReader&) = delete;
  PortReader& operator=(const PortReader&) = delete;

  // Hands every complete message to fn(data, size) in lane order; returns how many.
  std::size_t poll(const std::function<void(const unsigned char*, std::uint32_t)>& fn);
  // Sleeps until a sender may have written, wake() is called or `timeout` passes; returns at once
  // if keep_going is false. False: the timeout passed.
  bool wait(std::chrono::milliseconds timeout, const std::atomic<bool>& keep_going);
  void wake();
  const std::string& path() const { return path_; }

 private:
  PortReader(std::string path, int fd, Segment* seg);
  bool has_data() const;
  std::string path_;
  int fd_;
  Segment* seg_;
};

// The sending end: one lane of one port.
class PortWriter {
 public:
  enum class Push { kOk, kFull, kClosed };
  // nullptr (reason in *why) if the port has no live reader or every lane is taken.
  static std::unique_ptr<PortWriter> open(const std::string& directory, std::uint32_t port,
                                          std::string* why);
  ~PortWriter();
  PortWriter(const PortWriter&) = delete;
  PortWriter& operator=(const PortWriter&) = delete;

  // Never blocks. kClosed: the reader closed the port; open it again to reach a new reader.
  Push push(const void* data, std::uint32_t size);
  std::size_t lane() const { return lane_; }

 private:
  PortWriter(int fd, Segment* seg, std::size_t lane);
  int fd_;
  Segment* seg_;
  std::size_t lane_;
};

}  // namespace shm
}  // namespace ahrs::drivers::dds
